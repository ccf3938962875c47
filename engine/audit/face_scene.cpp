#include "engine/audit/face_scene.h"

#include <algorithm>
#include <limits>
#include <mutex>
#include <new>

#include <embree3/rtcore.h>
#include <tbb/parallel_sort.h>

#include "engine/mesh/topology.h"
#include "engine/util/parallel.h"

namespace xmpvo {

namespace {

// A facet keyed by its sorted vertex triple; facets of one face sort next to each other.
struct FacetKey {
  uint32_t v[3];
  uint32_t facet;
  bool operator<(const FacetKey& o) const {
    if (v[0] != o.v[0]) return v[0] < o.v[0];
    if (v[1] != o.v[1]) return v[1] < o.v[1];
    if (v[2] != o.v[2]) return v[2] < o.v[2];
    return facet < o.facet;
  }
  bool SameFace(const FacetKey& o) const { return v[0] == o.v[0] && v[1] == o.v[1] && v[2] == o.v[2]; }
};

const char* ErrorName(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "error";
}

// Embree reports the message through this callback and the code through
// rtcGetDeviceError; the last message is kept per thread for TakeError.
thread_local std::string last_embree_message;

void OnEmbreeError(void*, RTCError code, const char* message) {
  last_embree_message = std::string(ErrorName(code)) + (message ? std::string(": ") + message : "");
}

// Per-ray state handed to the filter through the intersect context (Embree's documented
// way to extend RTCIntersectContext: it must be the first member).
struct HitContext {
  RTCIntersectContext context;
  std::vector<uint32_t>* faces;
  bool overflow;
};

// Records every hit and rejects it, so traversal goes on to the end of the ray.
void RecordAndReject(const RTCFilterFunctionNArguments* args) {
  HitContext* hc = reinterpret_cast<HitContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    args->valid[i] = 0;
    try {
      hc->faces->push_back(RTCHitN_primID(args->hit, args->N, i));
    } catch (...) {  // never let an exception into Embree
      hc->overflow = true;
    }
  }
}

}  // namespace

Result<CellFaces> BuildCellFaces(const TetMesh& mesh) {
  const uint32_t nt = mesh.num_tets();
  const size_t nf = 4 * size_t(nt);
  std::vector<FacetKey> keys(nf);
  ParallelFor<uint32_t>(0, nt, 4096, [&](uint32_t t) {
    for (uint32_t k = 0; k < 4; ++k) {
      const uint32_t facet = 4 * t + k;
      std::array<uint32_t, 3> v = FacetVertices(mesh, facet);
      std::sort(v.begin(), v.end());
      keys[facet] = {{v[0], v[1], v[2]}, facet};
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());

  // partner[facet]: the other facet of its face, kNoCell on the boundary.
  std::vector<uint32_t> partner(nf, kNoCell);
  for (size_t i = 0; i < nf;) {
    size_t j = i + 1;
    while (j < nf && keys[j].SameFace(keys[i])) ++j;
    if (j - i > 2) {
      std::string cells;
      for (size_t m = i; m < j && m < i + 6; ++m)
        cells += (cells.empty() ? "" : ", ") + std::to_string(mesh.tet_input[keys[m].facet >> 2]);
      return Status::Error(mesh.source + ": non-manifold mesh: the face with vertices " +
                           std::to_string(keys[i].v[0]) + ", " + std::to_string(keys[i].v[1]) + ", " +
                           std::to_string(keys[i].v[2]) + " is shared by " + std::to_string(j - i) +
                           " cells (input indices " + cells + "); the audit needs at most two per face");
    }
    if (j - i == 2) {
      partner[keys[i].facet] = keys[i + 1].facet;
      partner[keys[i + 1].facet] = keys[i].facet;
    }
    i = j;
  }
  keys = {};

  // Faces numbered in facet order (tet order is spatially coherent after reordering).
  CellFaces faces;
  faces.tet_face.assign(nf, kNoCell);
  size_t count = 0;
  for (size_t f = 0; f < nf; ++f) count += (partner[f] == kNoCell || partner[f] > f);
  if (count >= kNoCell) return Status::Error(mesh.source + ": too many faces for 32-bit face indices");
  faces.num_faces = static_cast<uint32_t>(count);
  faces.vertex.reserve(3 * count + 4);
  faces.cell.reserve(2 * count);
  uint32_t id = 0;
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t p = partner[f];
    if (p != kNoCell && p < f) continue;
    const std::array<uint32_t, 3> v = FacetVertices(mesh, static_cast<uint32_t>(f));
    faces.vertex.insert(faces.vertex.end(), v.begin(), v.end());
    faces.cell.push_back(static_cast<uint32_t>(f >> 2));
    faces.cell.push_back(p == kNoCell ? kNoCell : p >> 2);
    faces.tet_face[f] = id;
    if (p != kNoCell) faces.tet_face[p] = id;
    ++id;
  }
  faces.vertex.insert(faces.vertex.end(), 4, 0u);
  return faces;
}

Result<std::shared_ptr<EmbreeDevice>> EmbreeDevice::Create() {
  std::shared_ptr<EmbreeDevice> d(new EmbreeDevice());
  RTCDevice device = rtcNewDevice(nullptr);
  if (!device)
    return Status::Error(std::string("cannot start Embree: ") + ErrorName(rtcGetDeviceError(nullptr)) +
                         " (Embree 3 needs a CPU with SSE2 or better)");
  rtcSetDeviceErrorFunction(device, OnEmbreeError, nullptr);
  d->device_ = device;
  return d;
}

EmbreeDevice::~EmbreeDevice() {
  if (device_) rtcReleaseDevice(static_cast<RTCDevice>(device_));
}

Status EmbreeDevice::TakeError(const std::string& what) const {
  const RTCError e = rtcGetDeviceError(static_cast<RTCDevice>(device_));
  if (e == RTC_ERROR_NONE) return Status::Ok();
  std::string message = last_embree_message.empty() ? ErrorName(e) : last_embree_message;
  last_embree_message.clear();
  return Status::Error(what + ": Embree error: " + message);
}

Result<std::unique_ptr<FaceScene>> FaceScene::Create(std::shared_ptr<EmbreeDevice> device,
                                                     const TetMesh& mesh, const CellFaces& faces,
                                                     const Vec3& eye) {
  std::unique_ptr<FaceScene> s(new FaceScene());
  s->device_ = std::move(device);
  s->mesh_ = &mesh;
  RTCDevice dev = static_cast<RTCDevice>(s->device_->handle());
  const std::string what = mesh.source + ": building the audit's ray-tracing scene";
  // A previous failure on this thread must not be blamed on this build.
  (void)s->device_->TakeError(what);

  RTCScene scene = rtcNewScene(dev);
  if (!scene) return s->device_->TakeError(what);
  s->scene_ = scene;
  // ROBUST: watertight triangle tests, so no ray slips between two faces sharing an edge.
  // LOW scene quality gives a two-level structure whose geometry BVH can be refitted,
  // which is what moving the eye needs (the topology of the BVH stays right).
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);

  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (!geom) return s->device_->TakeError(what);
  s->geometry_ = geom;
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_REFIT);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, faces.vertex.data(), 0,
                             3 * sizeof(uint32_t), faces.num_faces);
  s->vertices_ = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             3 * sizeof(float), mesh.num_vertices()));
  if (!s->vertices_) return s->device_->TakeError(what);
  rtcSetGeometryIntersectFilterFunction(geom, RecordAndReject);
  rtcAttachGeometryByID(scene, geom, 0);
  if (Status st = s->device_->TakeError(what); !st.ok()) return st;
  if (Status st = s->SetEye(eye); !st.ok()) return st;
  return s;
}

FaceScene::~FaceScene() {
  if (geometry_) rtcReleaseGeometry(static_cast<RTCGeometry>(geometry_));
  if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

Status FaceScene::SetEye(const Vec3& eye) {
  eye_ = eye;
  const TetMesh& mesh = *mesh_;
  ParallelForChunks<uint32_t>(0, mesh.num_vertices(), 8192, [&](uint32_t lo, uint32_t hi) {
    for (uint32_t v = lo; v < hi; ++v) {
      const double* p = mesh.position(v);
      for (int k = 0; k < 3; ++k) vertices_[3 * size_t(v) + k] = static_cast<float>(p[k] - eye[k]);
    }
  });
  RTCGeometry geom = static_cast<RTCGeometry>(geometry_);
  rtcUpdateGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geom);
  rtcCommitScene(static_cast<RTCScene>(scene_));
  return device_->TakeError(mesh.source + ": committing the audit's ray-tracing scene");
}

bool FaceScene::CollectHits(const float org[3], const float dir[3], std::vector<uint32_t>* faces) const {
  HitContext hc;
  rtcInitIntersectContext(&hc.context);
  hc.faces = faces;
  hc.overflow = false;
  RTCRayHit rh;
  rh.ray.org_x = org[0], rh.ray.org_y = org[1], rh.ray.org_z = org[2];
  rh.ray.dir_x = dir[0], rh.ray.dir_y = dir[1], rh.ray.dir_z = dir[2];
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(static_cast<RTCScene>(scene_), &hc.context, &rh);
  return !hc.overflow;
}

}  // namespace xmpvo
