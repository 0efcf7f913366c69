# The plugin SDK: header-only, Eigen and Boost.DLL's header only.
add_library(nbv_sdk INTERFACE)
add_library(nbv::sdk ALIAS nbv_sdk)
set_target_properties(nbv_sdk PROPERTIES EXPORT_NAME sdk)
target_include_directories(nbv_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(nbv_sdk INTERFACE Eigen3::Eigen Boost::headers)
target_compile_features(nbv_sdk INTERFACE cxx_std_20)

include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/nbv_sdk_helpers.cmake)

install(DIRECTORY nbv DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(TARGETS nbv_sdk EXPORT nbv_sdk_targets)
install(EXPORT nbv_sdk_targets NAMESPACE nbv:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nbv_sdk)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/nbv_sdkConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/nbv_sdkConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nbv_sdk)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/nbv_sdkConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/nbv_sdkConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/nbv_sdkConfigVersion.cmake
  cmake/nbv_sdk_helpers.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/nbv_sdk)
