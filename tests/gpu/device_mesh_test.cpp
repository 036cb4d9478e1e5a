#include "engine/gpu/device_mesh.hpp"

#include <vector>

#include <gtest/gtest.h>

#include "arap/topology.hpp"
#include "engine/gpu/buffer.hpp"
#include "gpu/gpu_test_support.hpp"

namespace {

using arap::Positions;

// Two triangles of a unit square in z = 0, moved by `offset`.
arap::Mesh square(const Eigen::Vector3d& offset) {
  arap::Mesh m;
  m.positions.resize(4, 3);
  m.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.positions.rowwise() += offset.transpose();
  m.triangles.resize(2, 3);
  m.triangles << 0, 1, 2, 0, 2, 3;
  return m;
}

std::vector<float> download(const engine::gpu::Context& context, const engine::gpu::Buffer& b,
                            std::size_t count) {
  std::vector<float> out(count);
  b.download(context, out.data(), count * 4);
  return out;
}

using DeviceMeshTest = test::GpuTest;

TEST_F(DeviceMeshTest, HoldsTheTopologyAndTheRestPose) {
  const arap::Mesh m = square(Eigen::Vector3d::Zero());
  const arap::Topology topology = arap::buildTopology(m.vertexCount(), m.triangles);
  engine::gpu::DeviceMesh mesh(context(), m, topology);
  EXPECT_EQ(mesh.vertexCount(), 4u);
  EXPECT_EQ(mesh.triangleCount(), 2u);
  std::vector<std::uint32_t> triangles(6), offsets(5), faces(topology.faceIds.size());
  mesh.triangles().download(context(), triangles.data(), 24);
  mesh.faceOffsets().download(context(), offsets.data(), 20);
  mesh.faceIds().download(context(), faces.data(), faces.size() * 4);
  EXPECT_TRUE(std::equal(triangles.begin(), triangles.end(), m.triangles.data()));
  EXPECT_EQ(offsets, topology.faceOffsets);
  EXPECT_EQ(faces, topology.faceIds);
  const auto positions = download(context(), mesh.positions(), 12);
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(positions[3 * i + c], float(m.positions(i, c)));
}

TEST_F(DeviceMeshTest, PublishesRelativeToItsOriginKeepingPrecisionFarFromZero) {
  // A square a million units away: absolute floats would keep only 1/16 of a unit.
  const Eigen::Vector3d far(1e6, -2e6, 3e6);
  const arap::Mesh m = square(far);
  engine::gpu::DeviceMesh mesh(context(), m, arap::buildTopology(4, m.triangles), far);
  EXPECT_EQ(mesh.origin(), far);
  Positions moved = m.positions;
  moved(2, 2) += 1e-3;
  mesh.publish(moved);
  const auto positions = download(context(), mesh.positions(), 12);
  EXPECT_NEAR(positions[3 * 2 + 2], 1e-3, 1e-9);
  EXPECT_NEAR(positions[3 * 2 + 0], 1.0, 1e-7);
}

// A frame takes the newest positions; the next publish goes into another buffer of the ring,
// so what the frame in flight reads stays as it was.
TEST_F(DeviceMeshTest, APublishAfterAFrameTookThePositionsWritesAnotherBuffer) {
  const arap::Mesh m = square(Eigen::Vector3d::Zero());
  engine::gpu::DeviceMesh mesh(context(), m, arap::buildTopology(4, m.triangles),
                               Eigen::Vector3d::Zero(), 2);
  ASSERT_EQ(mesh.positionBuffers(), 2u);
  const auto shifted = [&](double dz) {
    Positions p = m.positions;
    p.col(2).array() += dz;
    return p;
  };
  const auto zOf = [&](const engine::gpu::Buffer& b) { return download(context(), b, 12)[2]; };
  mesh.publish(shifted(1));
  const engine::gpu::Buffer& frameN = mesh.positionsForFrame();
  EXPECT_EQ(zOf(frameN), 1.0f);
  mesh.publish(shifted(2));  // frame N+1's pose, while frame N may still be on the device
  EXPECT_EQ(zOf(frameN), 1.0f);
  // Publishes no frame has taken yet share one buffer: frame N+1 reads the last of them.
  mesh.publish(shifted(3));
  EXPECT_EQ(zOf(frameN), 1.0f);
  const engine::gpu::Buffer& frameN1 = mesh.positionsForFrame();
  EXPECT_NE(frameN1.handle(), frameN.handle());
  EXPECT_EQ(zOf(frameN1), 3.0f);
  // Round the ring: frame N+2's publish reuses frame N's buffer (done by the caller's rule),
  // never frame N+1's.
  mesh.publish(shifted(4));
  EXPECT_EQ(zOf(frameN1), 3.0f);
  EXPECT_EQ(mesh.positionsForFrame().handle(), frameN.handle());
  EXPECT_EQ(zOf(frameN), 4.0f);
  EXPECT_EQ(mesh.version(), 5u);  // the rest pose and four publishes
}

TEST(ToDeviceFloats, WritesThreeOrFourFloatsPerRow) {
  Positions p(2, 3);
  p << 1, 2, 3, 4, 5, 6;
  float three[6], four[8];
  engine::gpu::toDeviceFloats(p, Eigen::Vector3d(1, 1, 1), three);
  engine::gpu::toDeviceFloats(p, Eigen::Vector3d(1, 1, 1), four, 4);
  const float expected3[] = {0, 1, 2, 3, 4, 5};
  const float expected4[] = {0, 1, 2, 0, 3, 4, 5, 0};
  EXPECT_TRUE(std::equal(three, three + 6, expected3));
  EXPECT_TRUE(std::equal(four, four + 8, expected4));
}

}  // namespace
