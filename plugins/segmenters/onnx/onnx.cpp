// Registers the plugin; the model and its documentation are in onnx_segmenter.h. The shipped
// models live in onnx_models/ beside this library (installed there; a link in the build tree).
#include <dlfcn.h>

#include <filesystem>

#include "onnx_segmenter.h"

namespace nbv {
namespace {

std::string shippedModelDir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&shippedModelDir), &info) == 0 || !info.dli_fname)
    return {};
  return (std::filesystem::path(info.dli_fname).parent_path() / "onnx_models").string();
}

class OnnxPlugin final : public OnnxSegmenter {
 public:
  OnnxPlugin() : OnnxSegmenter(shippedModelDir()) {}
};

}  // namespace
}  // namespace nbv

NBV_SEGMENTER_PLUGIN(nbv::OnnxPlugin, "onnx", "1.0.0",
                     "an ONNX segmentation network run with OpenCV dnn (shipped: shipyard_bisenet)")
