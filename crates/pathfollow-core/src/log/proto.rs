//! Hand-written prost messages with the wire layout of the schemas in `descriptor`.
//!
//! The Foxglove messages carry only the fields this logger fills (a decoder that knows the
//! full schema reads the others as their defaults; prost skips unknown fields when reading).
//! The `pathfollow.*` messages are complete. Field numbers must match `descriptor.rs`; the
//! test `log_descriptors` decodes these messages with the official `foxglove` crate's types.

#![allow(missing_docs)]

use prost_types::{Duration, Timestamp};
use std::string::String;
use std::vec::Vec;

/// `foxglove.Vector3` (and, with the same layout, `foxglove.Point3`).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FgVector3 {
    #[prost(double, tag = "1")]
    pub x: f64,
    #[prost(double, tag = "2")]
    pub y: f64,
    #[prost(double, tag = "3")]
    pub z: f64,
}

/// `foxglove.Quaternion`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FgQuaternion {
    #[prost(double, tag = "1")]
    pub x: f64,
    #[prost(double, tag = "2")]
    pub y: f64,
    #[prost(double, tag = "3")]
    pub z: f64,
    #[prost(double, tag = "4")]
    pub w: f64,
}

/// `foxglove.Color` (components in `[0, 1]`).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FgColor {
    #[prost(double, tag = "1")]
    pub r: f64,
    #[prost(double, tag = "2")]
    pub g: f64,
    #[prost(double, tag = "3")]
    pub b: f64,
    #[prost(double, tag = "4")]
    pub a: f64,
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FgPose {
    #[prost(message, optional, tag = "1")]
    pub position: Option<FgVector3>,
    #[prost(message, optional, tag = "2")]
    pub orientation: Option<FgQuaternion>,
}

/// `foxglove.FrameTransform`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgFrameTransform {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub parent_frame_id: String,
    #[prost(string, tag = "3")]
    pub child_frame_id: String,
    #[prost(message, optional, tag = "4")]
    pub translation: Option<FgVector3>,
    #[prost(message, optional, tag = "5")]
    pub rotation: Option<FgQuaternion>,
}

/// `foxglove.PoseInFrame`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgPoseInFrame {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub frame_id: String,
    #[prost(message, optional, tag = "3")]
    pub pose: Option<FgPose>,
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgKeyValuePair {
    #[prost(string, tag = "1")]
    pub key: String,
    #[prost(string, tag = "2")]
    pub value: String,
}

/// `foxglove.ArrowPrimitive`: points along +x of its pose; lengths in m.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct FgArrowPrimitive {
    #[prost(message, optional, tag = "1")]
    pub pose: Option<FgPose>,
    #[prost(double, tag = "2")]
    pub shaft_length: f64,
    #[prost(double, tag = "3")]
    pub shaft_diameter: f64,
    #[prost(double, tag = "4")]
    pub head_length: f64,
    #[prost(double, tag = "5")]
    pub head_diameter: f64,
    #[prost(message, optional, tag = "6")]
    pub color: Option<FgColor>,
}

/// `foxglove.LinePrimitive.Type`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum FgLineType {
    Strip = 0,
    Loop = 1,
    List = 2,
}

/// `foxglove.LinePrimitive`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgLinePrimitive {
    #[prost(enumeration = "FgLineType", tag = "1")]
    pub r#type: i32,
    #[prost(message, optional, tag = "2")]
    pub pose: Option<FgPose>,
    #[prost(double, tag = "3")]
    pub thickness: f64,
    #[prost(bool, tag = "4")]
    pub scale_invariant: bool,
    #[prost(message, repeated, tag = "5")]
    pub points: Vec<FgVector3>,
    #[prost(message, optional, tag = "6")]
    pub color: Option<FgColor>,
}

/// `foxglove.SceneEntity` (arrows and lines only).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgSceneEntity {
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    #[prost(string, tag = "2")]
    pub frame_id: String,
    #[prost(string, tag = "3")]
    pub id: String,
    #[prost(message, optional, tag = "4")]
    pub lifetime: Option<Duration>,
    #[prost(bool, tag = "5")]
    pub frame_locked: bool,
    #[prost(message, repeated, tag = "6")]
    pub metadata: Vec<FgKeyValuePair>,
    #[prost(message, repeated, tag = "7")]
    pub arrows: Vec<FgArrowPrimitive>,
    #[prost(message, repeated, tag = "11")]
    pub lines: Vec<FgLinePrimitive>,
}

/// `foxglove.SceneUpdate` (no deletions: entities are replaced by id).
#[derive(Clone, PartialEq, prost::Message)]
pub struct FgSceneUpdate {
    #[prost(message, repeated, tag = "2")]
    pub entities: Vec<FgSceneEntity>,
}

/// `pathfollow.Vector3`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfVector3 {
    #[prost(double, tag = "1")]
    pub x: f64,
    #[prost(double, tag = "2")]
    pub y: f64,
    #[prost(double, tag = "3")]
    pub z: f64,
}

/// `pathfollow.Pose`: position (m) and unit axis, world frame.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfPose {
    #[prost(message, optional, tag = "1")]
    pub position: Option<PfVector3>,
    #[prost(message, optional, tag = "2")]
    pub axis: Option<PfVector3>,
}

/// `pathfollow.ErrorState`: `s`, `d_y`, `d_z` in m; angles in rad.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfErrorState {
    #[prost(double, tag = "1")]
    pub s: f64,
    #[prost(double, tag = "2")]
    pub d_y: f64,
    #[prost(double, tag = "3")]
    pub theta_de: f64,
    #[prost(double, tag = "4")]
    pub d_z: f64,
    #[prost(double, tag = "5")]
    pub theta_ie: f64,
}

/// `pathfollow.ChainedState`: `x1`, `x2`, `x4` in m; `x3`, `x5` dimensionless.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfChainedState {
    #[prost(double, tag = "1")]
    pub x1: f64,
    #[prost(double, tag = "2")]
    pub x2: f64,
    #[prost(double, tag = "3")]
    pub x3: f64,
    #[prost(double, tag = "4")]
    pub x4: f64,
    #[prost(double, tag = "5")]
    pub x5: f64,
}

/// `pathfollow.ChainedInputs`: `u1` in m/s; `u2`, `u3` in 1/s.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfChainedInputs {
    #[prost(double, tag = "1")]
    pub u1: f64,
    #[prost(double, tag = "2")]
    pub u2: f64,
    #[prost(double, tag = "3")]
    pub u3: f64,
}

/// `pathfollow.Saturation`: per coil pair.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfSaturation {
    #[prost(bool, tag = "1")]
    pub x: bool,
    #[prost(bool, tag = "2")]
    pub y: bool,
    #[prost(bool, tag = "3")]
    pub z: bool,
}

/// `pathfollow.ControlStep`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfControlStep {
    #[prost(message, optional, tag = "1")]
    pub measured: Option<PfPose>,
    #[prost(message, optional, tag = "2")]
    pub truth: Option<PfPose>,
    #[prost(message, optional, tag = "3")]
    pub error: Option<PfErrorState>,
    #[prost(message, optional, tag = "4")]
    pub chained: Option<PfChainedState>,
    #[prost(message, optional, tag = "5")]
    pub inputs: Option<PfChainedInputs>,
    #[prost(double, tag = "6")]
    pub omega_y: f64,
    #[prost(double, tag = "7")]
    pub omega_z: f64,
    #[prost(message, optional, tag = "8")]
    pub desired_axis: Option<PfVector3>,
    #[prost(message, optional, tag = "9")]
    pub field: Option<PfVector3>,
    #[prost(uint32, tag = "10")]
    pub status: u32,
}

/// `pathfollow.Sample`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PfSample {
    #[prost(message, optional, tag = "1")]
    pub truth: Option<PfPose>,
    #[prost(message, optional, tag = "2")]
    pub field: Option<PfVector3>,
    #[prost(message, optional, tag = "3")]
    pub currents: Option<PfVector3>,
    #[prost(message, optional, tag = "4")]
    pub saturated: Option<PfSaturation>,
}

/// `pathfollow.ChannelSample`: an N-coil rig's channel currents at a `/sample` time.
#[derive(Clone, PartialEq, prost::Message)]
pub struct PfChannelSample {
    #[prost(double, repeated, tag = "1")]
    pub currents: Vec<f64>,
    #[prost(bool, tag = "2")]
    pub given_up_magnitude: bool,
    #[prost(bool, tag = "3")]
    pub given_up_gradient: bool,
}
