#pragma once

// OpenSim 4 model files (.osim) as kinematic models (core/kinematics).
//
// Bodies, the JointSet (CustomJoint with its SpatialTransform, PinJoint,
// SliderJoint, UniversalJoint, BallJoint, GimbalJoint, FreeJoint, PlanarJoint,
// WeldJoint), joint frames (PhysicalOffsetFrame translation and body-fixed
// X-Y-Z orientation, in parent and child), coordinates (default_value, range
// as limits when clamped, locked as limits [default, default]) and the
// MarkerSet. Each joint becomes a chain of one hinge or slider link per
// coordinate, in OpenSim's order (the translations of a CustomJoint in the
// parent frame, then its rotations, each about the frame the previous one
// produced); the chain's last link is the child body's frame (a fixed link
// follows when the child frame is offset from the body). An axis driven by a
// function of its joint's coordinate (LinearFunction, Constant,
// PolynomialFunction, SimmSpline, MultiplierFunction of one of these) becomes
// a coupled axis of that coordinate's link. DOF are named as OpenSim's
// coordinates, links of the chain "<joint>.<coordinate>".
//
// Elements that would change the kinematics and are not supported (OpenSim 3
// files, other joint types and functions, enforced constraints, coupling to a
// coordinate of another joint, length units other than metres) are an
// InputError naming the element and its line. Dynamics (mass, forces,
// geometry, wrap objects) is ignored: it does not move a marker.

#include <cstdint>
#include <string>

#include "core/kinematics/model.h"

namespace mc {

Model ReadOsimModel(const std::string& path);
Model ParseOsimModel(const std::string& text, const std::string& source_name);

// OpenSim's ground is Y-up, the toolchain's world Z-up: the model's root
// hangs from the world at world_from_ground = Rx(+90 deg) (ground +Y -> world
// +Z), the rotation mc-import applies to Y-up TRC files, so that OpenSim's
// TRC files and models meet in one world with OpenSim's coordinate values.
Rigid3d WorldFromGround();

// The time OpenSim gives frame `frame_index` of a trial imported from TRC
// (mc-import keeps TRC's Frame#, which counts from 1 at time 0):
// (frame_index - 1) / frame_rate_hz. The .mot writer and --ik-setup's time
// range use it.
double OpenSimFrameTime(int64_t frame_index, double frame_rate_hz);

// True for a path ending in ".osim" (the readers' dispatch).
bool IsOsimPath(const std::string& path);

}  // namespace mc
