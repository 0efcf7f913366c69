nbv_bench_plugin(nbv_segmenter_onnx onnx.cpp)
target_link_libraries(nbv_segmenter_onnx PRIVATE opencv_core opencv_imgproc opencv_dnn ${CMAKE_DL_LIBS})

# Shipped models go to onnx_models/ beside the plugin library: installed as a copy, and in the
# build tree as a link to the source folder, so a model written after configuring is seen too.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/models/ DESTINATION ${NBV_INSTALL_PLUGIN_DIR}/onnx_models)
file(MAKE_DIRECTORY ${NBV_PLUGIN_OUTPUT_DIR})
if(NOT EXISTS ${NBV_PLUGIN_OUTPUT_DIR}/onnx_models)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/models ${NBV_PLUGIN_OUTPUT_DIR}/onnx_models
    SYMBOLIC COPY_ON_ERROR)
endif()
