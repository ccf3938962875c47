// SPDX-License-Identifier: Apache-2.0
// FaceScene: every face of a TetMesh once, as an Embree 3 triangle scene, for the audit.
// The only file of xmpvo that talks to Embree for the audit; nothing here is shared with
// the sorters. Vertex coordinates are stored as floats RELATIVE TO THE EYE, so float
// precision is spent near the viewpoint: SetEye rewrites them and refits the BVH
// (two-level scene with a refitted geometry; measured costs: docs/design-notes.md).
// Faces are only candidates: the audit re-decides every hit in double precision.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "engine/geometry/camera.h"
#include "engine/mesh/tet_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

inline constexpr double kMinRayReach = 1e-12, kMaxRayReach = 1e12;

// The faces of a mesh, view-independent. Face f has vertices vertex[3f..3f+2], oriented
// out of cell[2f] (so (b-a) x (c-a) points from cell[2f] to cell[2f+1]); cell[2f+1] is
// kNoCell on the boundary. tet_face[4t+k] is the face of facet k of tet t (kTetFace).
struct CellFaces {
  std::vector<uint32_t> vertex;    // 3 per face, then 4 padding entries (Embree reads 16 bytes)
  std::vector<uint32_t> cell;      // 2 per face
  std::vector<uint32_t> tet_face;  // 4 per tet
  uint32_t num_faces = 0;
};

// Pairs the facets of all tets in expected linear time. Fails, naming the mesh and the
// cells' input indices, when a face is shared by more than two tets (non-manifold).
Result<CellFaces> BuildCellFaces(const TetMesh& mesh);

// One Embree device. Thread-safe: scenes may be created and committed concurrently.
class EmbreeDevice {
 public:
  static Result<std::shared_ptr<EmbreeDevice>> Create();
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  // OK, or the pending device error (code and Embree's message) prefixed by `what`.
  Status TakeError(const std::string& what) const;
  void* handle() const { return device_; }

 private:
  EmbreeDevice() = default;
  void* device_ = nullptr;  // RTCDevice
};

// A committed Embree scene of all faces, for one eye at a time. Not thread-safe while
// SetEye runs; CollectHits may run concurrently from many threads between SetEye calls.
class FaceScene {
 public:
  // Builds the scene for `eye`: all faces, or only the faces listed in `subset` (e.g. the
  // boundary faces; hits still report face indices of `faces`). `mesh`, `faces` and
  // `subset` must outlive the scene. A vertex gets the same float coordinates in every
  // scene, so a triangle is hit or missed alike whatever else the scene holds.
  static Result<std::unique_ptr<FaceScene>> Create(std::shared_ptr<EmbreeDevice> device,
                                                   const TetMesh& mesh, const CellFaces& faces,
                                                   const Vec3& eye,
                                                   const std::vector<uint32_t>* subset = nullptr);
  ~FaceScene();
  FaceScene(const FaceScene&) = delete;
  FaceScene& operator=(const FaceScene&) = delete;

  // Moves the viewpoint: rewrites the eye-relative float vertices and refits the BVH.
  // Fails when the farthest vertex is nearer than kMinRayReach or farther than
  // kMaxRayReach from the eye (single-precision rays resolve nothing there).
  Status SetEye(const Vec3& eye);
  const Vec3& eye() const { return eye_; }

  // Appends to `faces` the face of every hit along the ray from `org` in direction `dir`
  // (eye-relative floats), t in [0, infinity), in no particular order; a face may repeat.
  // Returns false if the list could not grow (out of memory).
  bool CollectHits(const float org[3], const float dir[3], std::vector<uint32_t>* faces) const;
  // The same for n <= 16 rays traced as one packet (faster for coherent rays such as
  // neighbouring pixels): the hits of ray i go to faces[i].
  bool CollectHits16(int n, const float (*org)[3], const float (*dir)[3],
                     std::vector<uint32_t>* const* faces) const;

 private:
  FaceScene() = default;
  std::shared_ptr<EmbreeDevice> device_;
  const TetMesh* mesh_ = nullptr;
  void* scene_ = nullptr;                   // RTCScene
  void* geometry_ = nullptr;                // RTCGeometry
  float* vertices_ = nullptr;               // Embree-owned vertex buffer, 3 floats per vertex
  const uint32_t* face_of_prim_ = nullptr;  // subset scenes: Embree primitive -> face
  Vec3 eye_{0, 0, 0};
};

// Face scenes of one mesh for concurrent callers with different eyes (the audit, the
// reference renderer): Acquire lends an idle scene moved to the eye (a refit) or builds a
// new one; the lease gives it back when it goes out of scope. A scene whose SetEye failed
// is dropped. `mesh` and `faces` must outlive the pool.
class FaceScenePool {
 public:
  // With `subset`, the scenes hold only those faces (FaceScene::Create).
  FaceScenePool(std::shared_ptr<EmbreeDevice> device, const TetMesh& mesh, const CellFaces& faces,
                const std::vector<uint32_t>* subset = nullptr)
      : device_(std::move(device)), mesh_(mesh), faces_(faces), subset_(subset) {}

  class Lease {
   public:
    Lease(FaceScenePool* pool, std::unique_ptr<FaceScene> scene)
        : pool_(pool), scene_(std::move(scene)) {}
    Lease(Lease&& o) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    ~Lease() {
      if (pool_ && scene_) pool_->GiveBack(std::move(scene_));
    }
    const FaceScene& operator*() const { return *scene_; }
    const FaceScene* operator->() const { return scene_.get(); }

   private:
    FaceScenePool* pool_;
    std::unique_ptr<FaceScene> scene_;
  };

  Result<Lease> Acquire(const Vec3& eye);
  // Builds one idle scene now (so the first Acquire only refits).
  Status Prepare(const Vec3& eye);

 private:
  void GiveBack(std::unique_ptr<FaceScene> scene);
  std::shared_ptr<EmbreeDevice> device_;
  const TetMesh& mesh_;
  const CellFaces& faces_;
  const std::vector<uint32_t>* subset_;
  std::mutex mu_;
  std::vector<std::unique_ptr<FaceScene>> idle_;
};

// What the audit and the reference renderer both start from: the faces of a mesh, an
// Embree device, the mesh's bounds, and a pool of face scenes over them. The pool refers
// to `faces`, so an instance must not move after Build (both keep it behind a pointer).
struct MeshFaceScenes {
  const TetMesh* mesh = nullptr;
  CellFaces faces;
  std::shared_ptr<EmbreeDevice> device;
  BoundingBox bbox;
  double diagonal = 0;                            // of bbox
  mutable std::unique_ptr<FaceScenePool> scenes;  // one scene per concurrent caller

  // Fills the members for `mesh` (which must outlive them). Throws std::bad_alloc when
  // memory runs out, for the caller to report.
  Status Build(const TetMesh& mesh);
};

}  // namespace xmpvo
