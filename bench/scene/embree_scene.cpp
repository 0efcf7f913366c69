#include "scene/embree_scene.h"

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

namespace nbv {
namespace {

// Embree calls this from inside its API; throwing through C frames is undefined, so we record
// the first error and throw once the call has returned.
struct ErrorLog {
  std::mutex mutex;
  std::string first;
};

void onEmbreeError(void* user, RTCError code, const char* message) {
  auto* log = static_cast<ErrorLog*>(user);
  std::lock_guard<std::mutex> lock(log->mutex);
  if (log->first.empty())
    log->first = "Embree error " + std::to_string(int(code)) + ": " + (message ? message : "");
}

ErrorLog& errorLog() {
  static ErrorLog log;
  return log;
}

void check(RTCDevice device, const char* what) {
  const RTCError code = device ? rtcGetDeviceError(device) : rtcGetDeviceError(nullptr);
  ErrorLog& log = errorLog();
  std::string message;
  {
    std::lock_guard<std::mutex> lock(log.mutex);
    message.swap(log.first);
  }
  if (code != RTC_ERROR_NONE || !message.empty())
    throw std::runtime_error(
        std::string("EmbreeScene: ") + what +
        " failed: " + (message.empty() ? "error code " + std::to_string(int(code)) : message));
}

}  // namespace

EmbreeScene::EmbreeScene(const SceneDescription& scene) {
  device_ = rtcNewDevice(nullptr);
  if (!device_) check(nullptr, "rtcNewDevice");
  rtcSetDeviceErrorFunction(device_, onEmbreeError, &errorLog());
  try {
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_NONE);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    check(device_, "rtcNewScene");
    unsigned next_id = 0;
    for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
      const TriangleMesh& mesh = scene.meshes[m];
      if (mesh.triangles.empty()) continue;
      // Embree reads indices unchecked; a bad one would read out of bounds at trace time.
      for (const auto& t : mesh.triangles)
        if ((t.array() < 0).any() || (t.array() >= int(mesh.vertices.size())).any())
          throw std::invalid_argument("EmbreeScene: mesh '" + mesh.name +
                                      "' has a triangle index outside its " +
                                      std::to_string(mesh.vertices.size()) + " vertices");
      RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
      // Copies (not shared buffers): Embree wants vertex buffers padded for 16-byte loads, and
      // Eigen::Vector3f arrays are packed to 12 bytes.
      auto* vertices = static_cast<float*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                  3 * sizeof(float), mesh.vertices.size()));
      auto* indices = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                  3 * sizeof(unsigned), mesh.triangles.size()));
      if (!vertices || !indices) {
        rtcReleaseGeometry(geom);
        check(device_, "rtcSetNewGeometryBuffer");
        throw std::runtime_error("EmbreeScene: cannot allocate buffers for mesh " + mesh.name);
      }
      for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
        std::memcpy(vertices + 3 * i, mesh.vertices[i].data(), 3 * sizeof(float));
      for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
        for (int c = 0; c < 3; ++c) indices[3 * i + c] = unsigned(mesh.triangles[i][c]);
      rtcCommitGeometry(geom);
      rtcAttachGeometryByID(scene_, geom, next_id);
      rtcReleaseGeometry(geom);
      check(device_, ("adding mesh " + mesh.name).c_str());
      geom_class_.push_back(mesh.class_id);
      geom_mesh_.push_back(int(m));
      ++next_id;
    }
    rtcCommitScene(scene_);
    check(device_, "rtcCommitScene");
  } catch (...) {
    if (scene_) rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
    throw;
  }
}

EmbreeScene::~EmbreeScene() {
  if (scene_) rtcReleaseScene(scene_);
  if (device_) rtcReleaseDevice(device_);
}

}  // namespace nbv
