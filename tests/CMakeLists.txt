set(IAPLAN_TEST_DIRS ${IAPLAN_STAGES})
if(TARGET iaplan)
  list(APPEND IAPLAN_TEST_DIRS app)  # CLI tests run the binary
endif()
foreach(stage IN LISTS IAPLAN_TEST_DIRS)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt")
    add_subdirectory(${stage})
  endif()
endforeach()
