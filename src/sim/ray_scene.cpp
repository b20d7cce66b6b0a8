#include "sim/ray_scene.hpp"

#include <algorithm>
#include <array>
#include <string>

#include <embree3/rtcore.h>

namespace ballast::sim {

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

namespace {

void init_ray(RTCRay& ray, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float max_m) {
  ray.org_x = o.x();
  ray.org_y = o.y();
  ray.org_z = o.z();
  ray.dir_x = d.x();
  ray.dir_y = d.y();
  ray.dir_z = d.z();
  ray.tnear = 0.0f;
  ray.tfar = max_m;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFU;
  ray.id = 0;
  ray.flags = 0;
}

}  // namespace

Result<std::unique_ptr<RayScene>> RayScene::create(const WorldGeometry& geometry) {
  std::unique_ptr<RayScene> self(new RayScene());
  self->impl_ = std::make_unique<Impl>();
  Impl& impl = *self->impl_;
  // threads=1: the BVH is built on the calling thread (deterministic; no worker pool of our own).
  impl.device = rtcNewDevice("threads=1,set_affinity=0");
  if (impl.device == nullptr)
    return Error{"embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")"};
  impl.scene = rtcNewScene(impl.device);
  rtcSetSceneFlags(impl.scene, RTC_SCENE_FLAG_ROBUST);  // watertight edges between triangles
  rtcSetSceneBuildQuality(impl.scene, RTC_BUILD_QUALITY_HIGH);

  const auto& vertices = geometry.vertices();
  const auto& triangles = geometry.triangles();
  if (triangles.empty()) return Error{"embree: the world has no triangles"};
  RTCGeometry geom = rtcNewGeometry(impl.device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), triangles.size()));
  if (vb == nullptr || ib == nullptr) {
    rtcReleaseGeometry(geom);
    return Error{"embree: cannot allocate geometry buffers"};
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) vb[3 * i + static_cast<std::size_t>(k)] = static_cast<float>(vertices[i][k]);
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k) ib[3 * i + k] = triangles[i][k];
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl.scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl.scene);
  if (const RTCError err = rtcGetDeviceError(impl.device); err != RTC_ERROR_NONE) {
    return Error{"embree: scene build failed (error " + std::to_string(static_cast<int>(err)) + ")"};
  }
  self->triangle_count_ = triangles.size();
  return self;
}

RayScene::~RayScene() = default;

RayScene::Hit RayScene::cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_m) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  init_ray(rh.ray, origin, dir, max_m);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  Hit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.distance_m = rh.ray.tfar;
    hit.triangle = rh.hit.primID;
  }
  return hit;
}

bool RayScene::occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_m) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  init_ray(ray, origin, dir, max_m);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar = -inf on a hit
}

void RayScene::cast(const RayBatch& batch, float* distance_m, std::uint32_t* triangle, RayMode mode) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  const std::size_t n = batch.count;
  switch (mode) {
    case RayMode::kSingle: {
      for (std::size_t i = 0; i < n; ++i) {
        const Hit h =
            cast({batch.ox[i], batch.oy[i], batch.oz[i]}, {batch.dx[i], batch.dy[i], batch.dz[i]}, batch.tmax[i]);
        distance_m[i] = h.distance_m;
        triangle[i] = h.triangle;
      }
      return;
    }
    case RayMode::kPacket16: {
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      alignas(64) RTCRayHit16 packet;
      alignas(64) std::array<int, 16> valid{};
      for (std::size_t base = 0; base < n; base += 16) {
        const std::size_t m = std::min<std::size_t>(16, n - base);
        for (std::size_t k = 0; k < 16; ++k) {
          const std::size_t i = base + std::min(k, m - 1);
          valid[k] = k < m ? -1 : 0;
          packet.ray.org_x[k] = batch.ox[i];
          packet.ray.org_y[k] = batch.oy[i];
          packet.ray.org_z[k] = batch.oz[i];
          packet.ray.dir_x[k] = batch.dx[i];
          packet.ray.dir_y[k] = batch.dy[i];
          packet.ray.dir_z[k] = batch.dz[i];
          packet.ray.tnear[k] = 0.0f;
          packet.ray.tfar[k] = batch.tmax[i];
          packet.ray.time[k] = 0.0f;
          packet.ray.mask[k] = 0xFFFFFFFFU;
          packet.ray.id[k] = static_cast<unsigned>(k);
          packet.ray.flags[k] = 0;
          packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          packet.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid.data(), impl_->scene, &context, &packet);
        for (std::size_t k = 0; k < m; ++k) {
          const bool hit = packet.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
          distance_m[base + k] = hit ? packet.ray.tfar[k] : std::numeric_limits<float>::infinity();
          triangle[base + k] = hit ? packet.hit.primID[k] : kNoHit;
        }
      }
      return;
    }
    case RayMode::kStream: {
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      constexpr std::size_t kChunk = 256;
      std::array<RTCRayHit, kChunk> rays;
      for (std::size_t base = 0; base < n; base += kChunk) {
        const std::size_t m = std::min(kChunk, n - base);
        for (std::size_t k = 0; k < m; ++k) {
          const std::size_t i = base + k;
          init_ray(rays[k].ray, {batch.ox[i], batch.oy[i], batch.oz[i]}, {batch.dx[i], batch.dy[i], batch.dz[i]},
                   batch.tmax[i]);
          rays[k].hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rays[k].hit.primID = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect1M(impl_->scene, &context, rays.data(), static_cast<unsigned>(m), sizeof(RTCRayHit));
        for (std::size_t k = 0; k < m; ++k) {
          const bool hit = rays[k].hit.geomID != RTC_INVALID_GEOMETRY_ID;
          distance_m[base + k] = hit ? rays[k].ray.tfar : std::numeric_limits<float>::infinity();
          triangle[base + k] = hit ? rays[k].hit.primID : kNoHit;
        }
      }
      return;
    }
  }
}

}  // namespace ballast::sim
