# Writes OUT, the build id of the contract (idl/include/uavcov/dds/trust.h), at every build:
# "uavcov VERSION COMMIT[-dirty] COMPILER VERSION TYPE". The commit is the checkout's at
# build time, not at configure time, and "-dirty" marks uncommitted changes to tracked
# files. OUT is rewritten only when the id changes, so nothing recompiles otherwise.
# cmake -DSRC=<source dir> -DOUT=<header> -DREST=<"version compiler version type"> -P build_id.cmake
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SRC}
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT commit)
  set(commit "no-git")
else()
  execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SRC}
                  OUTPUT_VARIABLE changes ERROR_QUIET)
  if(changes)
    string(APPEND commit "-dirty")
  endif()
endif()
string(REPLACE "@COMMIT@" "${commit}" id "${REST}")
set(text "#define UAVCOV_BUILD_ID \"${id}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
