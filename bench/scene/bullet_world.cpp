#include "scene/bullet_world.h"

#include <btBulletCollisionCommon.h>

#include <mutex>

namespace nbv {

struct BulletWorld::Impl {
  // Bullet's triangle arrays point into these, so they live as long as the shapes.
  struct MeshData {
    std::vector<btScalar> vertices;
    std::vector<int> indices;
    std::unique_ptr<btTriangleIndexVertexArray> array;
    std::unique_ptr<btBvhTriangleMeshShape> shape;
    std::unique_ptr<btCollisionObject> object;
  };
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<MeshData> meshes;
  // The dispatcher's algorithm pool is not thread safe; queries are serialised.
  std::mutex mutex;

  struct AnyContact : btCollisionWorld::ContactResultCallback {
    bool hit = false;
    btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                             const btCollisionObjectWrapper*, int, int) override {
      if (cp.getDistance() <= 0) hit = true;
      return 0;
    }
  };

  bool overlap(const btVector3& p, double radius) {
    btSphereShape sphere{btScalar(radius)};
    btCollisionObject probe;
    probe.setCollisionShape(&sphere);
    btTransform t;
    t.setIdentity();
    t.setOrigin(p);
    probe.setWorldTransform(t);
    AnyContact result;
    world.contactTest(&probe, result);
    return result.hit;
  }
};

namespace {
btVector3 bt(const Vec3& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }
}  // namespace

BulletWorld::BulletWorld(const SceneDescription& scene) : impl_(std::make_unique<Impl>()) {
  impl_->meshes.reserve(scene.meshes.size());
  for (const TriangleMesh& mesh : scene.meshes) {
    if (mesh.triangles.empty()) continue;
    Impl::MeshData& d = impl_->meshes.emplace_back();
    d.vertices.reserve(3 * mesh.vertices.size());
    for (const auto& v : mesh.vertices)
      for (int c = 0; c < 3; ++c) d.vertices.push_back(btScalar(v[c]));
    d.indices.reserve(3 * mesh.triangles.size());
    for (const auto& t : mesh.triangles)
      for (int c = 0; c < 3; ++c) d.indices.push_back(t[c]);
    d.array = std::make_unique<btTriangleIndexVertexArray>(
        int(mesh.triangles.size()), d.indices.data(), int(3 * sizeof(int)),
        int(mesh.vertices.size()), d.vertices.data(), int(3 * sizeof(btScalar)));
    d.shape = std::make_unique<btBvhTriangleMeshShape>(d.array.get(), true);
    // The referee measures against the true surface, so no collision margin on the scene side.
    d.shape->setMargin(0);
    d.object = std::make_unique<btCollisionObject>();
    d.object->setCollisionShape(d.shape.get());
    d.object->setCollisionFlags(d.object->getCollisionFlags() |
                                btCollisionObject::CF_STATIC_OBJECT);
    impl_->world.addCollisionObject(d.object.get());
  }
  impl_->world.updateAabbs();
}

BulletWorld::~BulletWorld() {
  for (auto& d : impl_->meshes) impl_->world.removeCollisionObject(d.object.get());
}

bool BulletWorld::overlaps(const Vec3& p, double radius) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->overlap(bt(p), radius);
}

bool BulletWorld::sweepHits(const Vec3& a, const Vec3& b, double radius) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  // A sweep that starts or ends in contact is not reliably reported by the cast, so both ends
  // are tested for overlap first; a zero-length sweep is just that test.
  if (impl_->overlap(bt(a), radius) || impl_->overlap(bt(b), radius)) return true;
  if ((b - a).norm() < 1e-9) return false;
  btSphereShape sphere{btScalar(radius)};
  btTransform from, to;
  from.setIdentity();
  to.setIdentity();
  from.setOrigin(bt(a));
  to.setOrigin(bt(b));
  btCollisionWorld::ClosestConvexResultCallback result(from.getOrigin(), to.getOrigin());
  impl_->world.convexSweepTest(&sphere, from, to, result);
  return result.hasHit();
}

}  // namespace nbv
