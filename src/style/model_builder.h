#pragma once
// buildModel: from a parsed scene to the immutable Model (head, roots, sections, the
// strip, cluster and strand skeletons with their rest shapes, dynamics blocks).

#include "core/hair_curves.h"
#include "core/mesh.h"
#include "core/model.h"
#include "core/scene.h"

namespace hairlod::style {

/// Builds the model. `head_obj` is the mesh named by scene.head.mesh (nullptr: built-in
/// head); `rest_curves` the curves of scene.hair.file (nullptr: generated hairstyle).
/// With rest curves, each curve is one strand (at most hair.strands of them, chosen as
/// blue noise over their roots), resampled onto its section's node count; cluster and
/// strip skeletons take the node-wise mean of their strands. `body_obj` is the mesh named by
/// scene.body.mesh when that is an OBJ (nullptr: the built-in "shoulders", or none; see
/// buildHead). Throws InputError (naming the scene) when the hair cannot be built, e.g. too
/// few strands for the strips.
Model buildModel(const SceneDesc& scene, const TriangleMesh* head_obj = nullptr,
                 const HairCurves* rest_curves = nullptr, const TriangleMesh* body_obj = nullptr);

/// The pool's node masses from its segment lengths: linear_density (kg/m) × half of each
/// segment at a node.
void setMasses(SkeletonPool& pool, float linear_density);

/// Groups a pool's skeletons into dynamics blocks of kLanes with equal node counts, with
/// their joints' constants (rest_target, or rest_direction where that is empty), lengths
/// and masses (setMasses first).
void buildBlocks(SkeletonPool& pool);

}  // namespace hairlod::style
