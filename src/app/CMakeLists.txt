# The CLI. Each subcommand lives in its own cmd_<name>.cpp and registers itself with the command registry,
# so stages add commands without touching main.cpp.
file(GLOB IAPLAN_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(iaplan ${IAPLAN_APP_SOURCES})
target_include_directories(iaplan PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
set(IAPLAN_APP_DEPS)
foreach(stage IN LISTS IAPLAN_STAGES)
  if(TARGET iaplan_${stage})
    list(APPEND IAPLAN_APP_DEPS iaplan::${stage})
  endif()
endforeach()
target_link_libraries(iaplan PRIVATE ${IAPLAN_APP_DEPS} CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(iaplan PRIVATE -Wall -Wextra -Wpedantic)
