add_subdirectory(uavcov)
add_subdirectory(python)
