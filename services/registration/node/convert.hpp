#pragma once
// The only place where registration's core types meet the IDL types.
#include <string_view>

#include <vantage/msg/common.h>
#include <vantage/msg/model.h>

#include "vantage/registration/registrar.hpp"
#include "vantage/scene/scene.hpp"

namespace vantage::registration::node {

/// The IDL status for a core result (the IDL has no held-back/fused-at-reported distinction: the
/// reason text carries it, prefixed with the core status).
msg::RegistrationStatus to_msg_status(const ScanResult& result);
msg::RegisteredScan to_msg(const msg::Header& header, const ScanResult& result);
msg::ModelUpdate to_msg(const msg::Header& header, const ModelUpdate& update);
/// The ROI box of a scene setup (its box when given, else the bounding sphere's cube).
Aabb roi_box(const scene::RegionOfInterest& roi);

}  // namespace vantage::registration::node
