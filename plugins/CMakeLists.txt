# One folder per plugin, grouped by kind. Each folder's CMakeLists calls nbv_bench_plugin().
# nbv_bench_plugin(<name> <sources...>): an in-tree plugin, built into bin/plugins and installed.
function(nbv_bench_plugin target)
  nbv_add_plugin(${target} SOURCES ${ARGN} OUTPUT_DIR ${NBV_PLUGIN_OUTPUT_DIR})
  target_compile_options(${target} PRIVATE ${NBV_WARNINGS})
  install(TARGETS ${target} LIBRARY DESTINATION ${NBV_INSTALL_PLUGIN_DIR})
  set_property(GLOBAL APPEND PROPERTY NBV_PLUGIN_TARGETS ${target})
endfunction()

foreach(kind sensors segmenters gains planners)
  file(GLOB _dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*)
  foreach(dir ${_dirs})
    if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endforeach()
