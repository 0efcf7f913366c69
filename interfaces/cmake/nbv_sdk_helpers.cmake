# nbv_add_plugin(<target> SOURCES <files...> [OUTPUT_DIR <dir>])
# Builds a plugin library the bench can load: a shared module named <target>.so with hidden
# visibility, linked against the SDK only. Name plugins nbv_<kind>_<name> so the loader finds them.
function(nbv_add_plugin target)
  cmake_parse_arguments(ARG "" "OUTPUT_DIR" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET nbv::sdk)
    target_link_libraries(${target} PRIVATE nbv::sdk)
  else()
    target_link_libraries(${target} PRIVATE nbv_sdk)
  endif()
  if(ARG_LIBRARIES)
    target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
  endif()
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    CXX_STANDARD 20
    CXX_STANDARD_REQUIRED ON)
  if(ARG_OUTPUT_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIR})
  endif()
endfunction()
