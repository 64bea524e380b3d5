add_subdirectory(uavcov)
