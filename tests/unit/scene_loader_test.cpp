// Scene YAML loading: errors with file:line, units and up axes per format, class rules, a large
// binary STL, and the committed ci_dock scene.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>

#include "scene/scene.h"

namespace nbv {
namespace {

namespace fs = std::filesystem;

class SceneLoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("nbv_scene_loader_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  // A scene with the given object block (indented list items) and otherwise valid keys.
  std::string scene(const std::string& objects, const std::string& extra = "") const {
    return write("scene.yaml",
                 "name: test\n"
                 "workspace: {min: [-10, -10, -10], max: [10, 10, 10]}\n"
                 "start: {position: [0, 0, 0], yaw_deg: 90}\n" +
                     extra + "objects:\n" + objects);
  }
  std::string errorOf(const std::string& path) const {
    try {
      loadScene(path);
    } catch (const SceneError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

// One triangle (1,0,0) (0,2,0) (0,0,3) in each format.
const char* kObj = "o tri\nv 1 0 0\nv 0 2 0\nv 0 0 3\nf 1 2 3\n";
const char* kStl =
    "solid tri\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 0 2 0\nvertex 0 0 3\n"
    "endloop\nendfacet\nendsolid tri\n";

std::string dae(const std::string& asset, const std::string& node_extra = "") {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>)" +
         asset +
         R"(</asset>
  <library_geometries>
    <geometry id="g" name="g"><mesh>
      <source id="p"><float_array id="pa" count="9">1 0 0  0 2 0  0 0 3</float_array>
        <technique_common><accessor source="#pa" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s" name="s">
    <node id="hull_node" name="hull_node">)" +
         node_extra + R"(<instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
}

// The loaded vertices, sorted, so tests do not depend on assimp's vertex order.
std::vector<Eigen::Vector3f> sortedVertices(const SceneDescription& s) {
  std::vector<Eigen::Vector3f> v;
  for (const auto& m : s.meshes) v.insert(v.end(), m.vertices.begin(), m.vertices.end());
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  return v;
}

void expectVertices(const SceneDescription& s, std::vector<Eigen::Vector3f> expected) {
  std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  const auto got = sortedVertices(s);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_LT((got[i] - expected[i]).norm(), 1e-5f)
        << i << ": " << got[i].transpose() << " vs " << expected[i].transpose();
}

TEST_F(SceneLoaderTest, MinimalObjDefaults) {
  write("tri.obj", kObj);
  const auto s = loadScene(scene("  - {name: t, mesh: tri.obj}\n"));
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.classes.names,
            (std::vector<std::string>{"Unknown", "Sky", "Floor", "Vessel", "Harbor wall"}));
  EXPECT_EQ(s.classes.pivot, 0);
  EXPECT_EQ(s.classes.sky, 1);
  ASSERT_EQ(s.class_colours.size(), 5u);
  EXPECT_NEAR(s.class_colours[2].x(), 0.45f, 1e-6f);
  EXPECT_DOUBLE_EQ(s.start.yaw, M_PI / 2);
  EXPECT_EQ(s.workspace.min, Vec3(-10, -10, -10));
  EXPECT_EQ(s.assessment.min, s.workspace.min);  // defaults to the workspace
  EXPECT_EQ(s.assessment.max, s.workspace.max);
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].name, "t");
  EXPECT_EQ(s.meshes[0].class_id, 0);  // no rule matched: the pivot class
  EXPECT_EQ(s.triangleCount(), 1u);
  expectVertices(s, {{1, 0, 0}, {0, 2, 0}, {0, 0, 3}});
  EXPECT_EQ(s.hash.size(), 16u);
  EXPECT_EQ(s.hash.find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST_F(SceneLoaderTest, ObjUnitsUpAxisAndTransform) {
  write("tri.obj", kObj);
  // y-up file: file +y becomes world +z, file +z becomes world -y; then units, scale, rotation
  // (yaw 90: x -> y, y -> -x), translation.
  const auto s = loadScene(scene(
      "  - {name: t, mesh: tri.obj, units: 0.5, up: y, scale: [1, 2, 1], rotation_deg: [0, 0, 90],"
      " translation: [10, 0, 0]}\n"));
  // (1,0,0) -> up fix (1,0,0) -> *0.5 (0.5,0,0) -> scale (0.5,0,0) -> yaw (0,0.5,0)
  // (0,2,0) -> (0,0,2) -> (0,0,1) -> (0,0,1) -> (0,0,1)
  // (0,0,3) -> (0,-3,0) -> (0,-1.5,0) -> (0,-3,0) -> (3,0,0)
  expectVertices(s, {{10, 0.5f, 0}, {10, 0, 1}, {13, 0, 0}});
}

TEST_F(SceneLoaderTest, MirroringScaleKeepsOutwardWinding) {
  write("tri.obj", kObj);
  const auto plain = loadScene(scene("  - {name: t, mesh: tri.obj}\n"));
  const auto mirrored = loadScene(scene("  - {name: t, mesh: tri.obj, scale: [-1, 1, 1]}\n"));
  const auto normal = [](const TriangleMesh& m) {
    const auto& t = m.triangles[0];
    return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
  };
  const Eigen::Vector3f n0 = normal(plain.meshes[0]), n1 = normal(mirrored.meshes[0]);
  // The mirror image of the normal, not its negation.
  EXPECT_NEAR(n1.x(), -n0.x(), 1e-5f);
  EXPECT_NEAR(n1.y(), n0.y(), 1e-5f);
  EXPECT_NEAR(n1.z(), n0.z(), 1e-5f);
}

TEST_F(SceneLoaderTest, StlMillimetres) {
  write("tri.stl", kStl);
  const auto s = loadScene(scene("  - {name: t, mesh: tri.stl, units: 0.001}\n"));
  expectVertices(s, {{0.001f, 0, 0}, {0, 0.002f, 0}, {0, 0, 0.003f}});
}

TEST_F(SceneLoaderTest, ColladaCentimetresZUpByDefault) {
  write("tri.dae", dae(R"(<unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis>)"));
  const auto s = loadScene(scene("  - {name: t, mesh: tri.dae}\n"));
  expectVertices(s, {{0.01f, 0, 0}, {0, 0.02f, 0}, {0, 0, 0.03f}});
}

TEST_F(SceneLoaderTest, ColladaWithoutUpAxisIsYUp) {
  write("tri.dae", dae(R"(<unit meter="1"/>)"));
  const auto s = loadScene(scene("  - {name: t, mesh: tri.dae}\n"));
  expectVertices(s, {{1, 0, 0}, {0, 0, 2}, {0, -3, 0}});
}

TEST_F(SceneLoaderTest, ColladaXUp) {
  write("tri.dae", dae("<unit name='metre' meter = '1'/> <up_axis> X_UP </up_axis>"));
  const auto s = loadScene(scene("  - {name: t, mesh: tri.dae}\n"));
  // File +x becomes world +z, file +z becomes world -x.
  expectVertices(s, {{0, 0, 1}, {0, 2, 0}, {-3, 0, 0}});
}

TEST_F(SceneLoaderTest, ColladaUnitsAndUpOverridden) {
  write("tri.dae", dae(R"(<unit meter="0.01"/><up_axis>Y_UP</up_axis>)"));
  // The scene says the file is in 2 cm units and already z-up: the declared unit and axis yield.
  const auto s = loadScene(scene("  - {name: t, mesh: tri.dae, units: 0.02, up: z}\n"));
  expectVertices(s, {{0.02f, 0, 0}, {0, 0.04f, 0}, {0, 0, 0.06f}});
}

TEST_F(SceneLoaderTest, ColladaNodeTransformsHonoured) {
  write("tri.dae",
        dae(R"(<unit meter="0.5"/><up_axis>Z_UP</up_axis>)", "<translate>10 20 30</translate>"));
  const auto s = loadScene(scene("  - {name: t, mesh: tri.dae}\n"));
  // Node translation then the file unit (0.5 m).
  expectVertices(s, {{5.5f, 10, 15}, {5, 11, 15}, {5, 10, 16.5f}});
}

TEST_F(SceneLoaderTest, ClassRulesOnObjectAndNodeNames) {
  write("tri.obj", kObj);
  write("mixed.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "o quay_wall_a\nf 1 2 3\no crate\nf 1 2 4\n");
  const auto s =
      loadScene(scene("  - {name: my_HULL, mesh: tri.obj}\n"
                      "  - {name: stuff, mesh: mixed.obj}\n"
                      "  - {name: forced, mesh: mixed.obj, class: Floor, colour: [0, 1, 0]}\n",
                      "class_rules:\n  - {match: \"hull\", class: Vessel}\n"
                      "  - {match: \"^quay_wall\", class: Harbor wall}\n"));
  ASSERT_EQ(s.meshes.size(), 4u);
  EXPECT_EQ(s.meshes[0].name, "my_HULL");
  EXPECT_EQ(s.meshes[0].class_id, 3);  // case-insensitive match on the object name
  EXPECT_EQ(s.meshes[0].colour, s.class_colours[3]);
  EXPECT_EQ(s.meshes[1].name, "stuff/Harbor wall");  // node name rule
  EXPECT_EQ(s.meshes[1].class_id, 4);
  EXPECT_EQ(s.meshes[1].triangles.size(), 1u);
  EXPECT_EQ(s.meshes[2].name, "stuff/Unknown");  // no rule: pivot
  EXPECT_EQ(s.meshes[2].class_id, 0);
  EXPECT_EQ(s.meshes[3].name, "forced");  // explicit class beats the rules
  EXPECT_EQ(s.meshes[3].class_id, 2);
  EXPECT_EQ(s.meshes[3].triangles.size(), 2u);
  EXPECT_EQ(s.meshes[3].colour, Eigen::Vector3f(0, 1, 0));
}

TEST_F(SceneLoaderTest, CustomClassesPivotSkyAndColours) {
  write("tri.obj", kObj);
  const auto s = loadScene(scene("  - {name: t, mesh: tri.obj}\n",
                                 "classes: [Background, Ship]\npivot: Ship\nsky: null\n"
                                 "class_colours: {Ship: [0.1, 0.2, 0.3]}\n"));
  EXPECT_EQ(s.classes.size(), 2);
  EXPECT_EQ(s.classes.pivot, 1);
  EXPECT_EQ(s.classes.sky, -1);
  EXPECT_EQ(s.class_colours[1], Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(s.meshes[0].class_id, 1);
}

TEST_F(SceneLoaderTest, HashCoversMeshBytes) {
  write("tri.obj", kObj);
  const std::string path = scene("  - {name: t, mesh: tri.obj}\n");
  const std::string h1 = loadScene(path).hash;
  EXPECT_EQ(loadScene(path).hash, h1);
  write("tri.obj", std::string(kObj) + "# changed\n");
  EXPECT_NE(loadScene(path).hash, h1);
}

TEST_F(SceneLoaderTest, ErrorsNameFileAndLine) {
  write("tri.obj", kObj);
  const std::string p = (dir_ / "scene.yaml").string();
  // Lines 1-3 come from scene(); objects: is line 4 or later.
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.obj}\n", "bogus: 1\n"))
                .rfind(p + ":4: unknown key 'bogus'", 0),
            0u)
      << errorOf(scene("  - {name: t, mesh: tri.obj}\n", "bogus: 1\n"));
  EXPECT_EQ(errorOf(scene("  - name: t\n    mesh: tri.obj\n    colour: [1, 1]\n"))
                .rfind(p + ":7: 'colour' must be a list of 3 numbers", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - name: t\n    mesh: tri.obj\n    frobnicate: 2\n"))
                .rfind(p + ":7: unknown key 'frobnicate' in object", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - name: t\n    mesh: missing.obj\n"))
                .rfind(p + ":6: cannot read mesh file", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - name: t\n    mesh: tri.obj\n    class: Boat\n"))
                .rfind(p + ":7: unknown class 'Boat'; expected one of Unknown, Sky", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.obj, units: -1}\n"))
                .rfind(p + ":5: 'units' must be > 0", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.fbx}\n"))
                .rfind(p + ":5: mesh 'tri.fbx' has an unsupported extension", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.obj}\n  - {name: t, mesh: tri.obj}\n"))
                .rfind(p + ":6: object name 't' is used twice", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t}\n")).rfind(p + ":5: object has no 'mesh'", 0), 0u);
  // Start outside the workspace; syntax error; missing section.
  EXPECT_EQ(errorOf(write("s2.yaml",
                          "workspace: {min: [0, 0, 0], max: [1, 1, 1]}\n"
                          "start: {position: [2, 0, 0]}\nobjects: [{name: t, mesh: tri.obj}]\n"))
                .rfind((dir_ / "s2.yaml").string() + ":2: start position lies outside", 0),
            0u);
  EXPECT_EQ(errorOf(write("s3.yaml", "name: x\nworkspace: {min: [0, 0, 0]\n"))
                .rfind((dir_ / "s3.yaml").string() + ":", 0),
            0u);
  EXPECT_NE(errorOf(write("s3.yaml", "name: x\nworkspace: {min: [0, 0, 0]\n")).find("YAML syntax"),
            std::string::npos);
  EXPECT_EQ(errorOf(write("s4.yaml", "name: x\nstart: {position: [0, 0, 0]}\nobjects: []\n"))
                .rfind((dir_ / "s4.yaml").string() + ":1: the scene has no 'workspace'", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.obj}\n",
                          "assessment: {min: [0, 0, 0], max: [1, -1, 1]}\n"))
                .rfind(p + ":4: assessment min must be below max", 0),
            0u);
  EXPECT_EQ(errorOf(scene("  - {name: t, mesh: tri.obj}\n",
                          "class_rules:\n  - {match: \"(\", class: Vessel}\n"))
                .rfind(p + ":5: invalid regular expression", 0),
            0u);
  EXPECT_NE(errorOf((dir_ / "nope.yaml").string()).find("cannot read scene file"),
            std::string::npos);
}

// 50 000 triangles as a binary STL: a 125 x 200 grid of quads on z = 0, 1 cm cells.
TEST_F(SceneLoaderTest, LargeBinaryStl) {
  const int nx = 125, ny = 200;
  std::string bytes(80, '\0');
  const std::uint32_t count = 2u * nx * ny;
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  const auto put = [&](float a, float b, float c) {
    const float v[3] = {a, b, c};
    bytes.append(reinterpret_cast<const char*>(v), 12);
  };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const float x0 = i * 0.01f, x1 = (i + 1) * 0.01f, y0 = j * 0.01f, y1 = (j + 1) * 0.01f;
      put(0, 0, 1), put(x0, y0, 0), put(x1, y0, 0), put(x1, y1, 0), bytes.append(2, '\0');
      put(0, 0, 1), put(x0, y0, 0), put(x1, y1, 0), put(x0, y1, 0), bytes.append(2, '\0');
    }
  write("grid.stl", bytes);
  const auto s = loadScene(scene("  - {name: grid, mesh: grid.stl, class: Floor}\n"));
  EXPECT_EQ(s.triangleCount(), 50000u);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (const auto& v : s.meshes[0].vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  EXPECT_NEAR(lo.x(), 0.0f, 1e-6f);
  EXPECT_NEAR(hi.x(), 1.25f, 1e-5f);
  EXPECT_NEAR(hi.y(), 2.0f, 1e-5f);
  EXPECT_EQ(hi.z(), 0.0f);
  // Shared corners were joined: at most one vertex per grid point.
  EXPECT_LE(s.meshes[0].vertices.size(), std::size_t(nx + 1) * (ny + 1));
}

TEST(SceneCiDock, LoadsWithExpectedClassesAndBounds) {
  const auto s = loadScene(std::string(NBV_SOURCE_DIR) + "/scenes/ci_dock/scene.yaml");
  EXPECT_EQ(s.name, "ci_dock");
  EXPECT_EQ(s.classes.names,
            (std::vector<std::string>{"Unknown", "Sky", "Floor", "Vessel", "Harbor wall"}));
  EXPECT_EQ(s.classes.pivot, 0);
  EXPECT_EQ(s.classes.sky, 1);
  EXPECT_EQ(s.workspace.min, Vec3(1.0, -4.9, 1.1));
  EXPECT_EQ(s.workspace.max, Vec3(28.9, 4.9, 5.1));
  EXPECT_EQ(s.assessment.min, Vec3(0.0, -6.0, 0.0));
  EXPECT_EQ(s.assessment.max, Vec3(30.0, 6.0, 6.1));
  EXPECT_EQ(s.start.position, Vec3(2.5, 0.0, 2.5));
  EXPECT_EQ(s.start.yaw, 0.0);
  EXPECT_GT(s.triangleCount(), 1000u);
  EXPECT_LE(s.triangleCount(), 20000u);

  std::set<std::string> names;
  std::vector<std::size_t> per_class(5, 0);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e9f), hi = -lo;
  for (const auto& m : s.meshes) {
    names.insert(m.name);
    per_class.at(m.class_id) += m.triangles.size();
    for (const auto& v : m.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  }
  EXPECT_EQ(names,
            (std::set<std::string>{"floor", "harbor_walls", "vessel", "keel_blocks", "container"}));
  EXPECT_EQ(per_class[2], 12u);  // the floor slab
  EXPECT_EQ(per_class[4], 36u);  // three wall boxes
  EXPECT_GT(per_class[3], 1000u);
  EXPECT_EQ(per_class[0], 6u * 12u);  // five keel blocks and the container
  EXPECT_EQ(per_class[1], 0u);
  EXPECT_NEAR(lo.x(), 0.0f, 1e-6f);
  EXPECT_NEAR(hi.x(), 30.5f, 1e-5f);
  EXPECT_NEAR(lo.y(), -6.5f, 1e-5f);
  EXPECT_NEAR(hi.y(), 6.5f, 1e-5f);
  EXPECT_NEAR(lo.z(), -0.5f, 1e-5f);
  EXPECT_NEAR(hi.z(), 6.1f, 1e-5f);
}

}  // namespace
}  // namespace nbv
