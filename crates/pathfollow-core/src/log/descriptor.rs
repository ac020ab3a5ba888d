//! Protobuf schemas of the log as `google.protobuf.FileDescriptorSet`s, built in code.
//!
//! An MCAP channel with schema encoding `protobuf` carries, as schema data, a serialized
//! `FileDescriptorSet` holding the file that defines the message and every file it imports
//! (transitively), dependencies first. There is no `protoc` at build time, so the files are
//! described here as tables transcribed from the `.proto` files of the foxglove-sdk repository
//! (`schemas/proto/foxglove/*.proto`, every field, not only the ones this logger fills, so that
//! any decoder sees the standard schema) and from `google/protobuf/{timestamp,duration}.proto`.
//! The test `log_descriptors` checks them field by field against the descriptors shipped with
//! the official `foxglove` crate.

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, EnumDescriptorProto, EnumValueDescriptorProto, FieldDescriptorProto,
    FileDescriptorProto, FileDescriptorSet,
};
use std::string::{String, ToString};
use std::vec::Vec;

/// Type of a field in the tables below.
#[derive(Clone, Copy)]
enum Ty {
    Double,
    Bool,
    Str,
    Bytes,
    Fixed32,
    Int64,
    Int32,
    Uint32,
    /// A message, by its full name without the leading dot.
    Msg(&'static str),
    /// An enum, by its full name without the leading dot.
    Enum(&'static str),
}

/// One field: name, number, type, repeated.
type FieldSpec = (&'static str, i32, Ty, bool);

struct MessageSpec {
    name: &'static str,
    fields: &'static [FieldSpec],
    /// Nested enums: name and values.
    enums: &'static [(&'static str, &'static [(&'static str, i32)])],
}

struct FileSpec {
    name: &'static str,
    package: &'static str,
    dependencies: &'static [&'static str],
    messages: &'static [MessageSpec],
}

const fn single(name: &'static str, number: i32, ty: Ty) -> FieldSpec {
    (name, number, ty, false)
}

const fn repeated(name: &'static str, number: i32, ty: Ty) -> FieldSpec {
    (name, number, ty, true)
}

const fn message(name: &'static str, fields: &'static [FieldSpec]) -> MessageSpec {
    MessageSpec {
        name,
        fields,
        enums: &[],
    }
}

const XYZ: &[FieldSpec] = &[
    single("x", 1, Ty::Double),
    single("y", 2, Ty::Double),
    single("z", 3, Ty::Double),
];

const SECONDS_NANOS: &[FieldSpec] = &[
    single("seconds", 1, Ty::Int64),
    single("nanos", 2, Ty::Int32),
];

/// Pose, size (or scale) and colour: the head of most scene primitives.
const POSE: Ty = Ty::Msg("foxglove.Pose");
const COLOR: Ty = Ty::Msg("foxglove.Color");
const VECTOR3: Ty = Ty::Msg("foxglove.Vector3");
const POINT3: Ty = Ty::Msg("foxglove.Point3");

/// The package of the log's own numeric messages.
pub(crate) const PATHFOLLOW_FILE: &str = "pathfollow/log.proto";
/// The file of an N-coil rig's channel currents: apart from [`PATHFOLLOW_FILE`] so that the
/// schemas of a log of the three pairs stay as they were.
pub(crate) const CHANNELS_FILE: &str = "pathfollow/channels.proto";

const PF_VECTOR3: Ty = Ty::Msg("pathfollow.Vector3");
const PF_POSE: Ty = Ty::Msg("pathfollow.Pose");

static FILES: &[FileSpec] = &[
    FileSpec {
        name: "google/protobuf/timestamp.proto",
        package: "google.protobuf",
        dependencies: &[],
        messages: &[message("Timestamp", SECONDS_NANOS)],
    },
    FileSpec {
        name: "google/protobuf/duration.proto",
        package: "google.protobuf",
        dependencies: &[],
        messages: &[message("Duration", SECONDS_NANOS)],
    },
    FileSpec {
        name: "foxglove/Vector3.proto",
        package: "foxglove",
        dependencies: &[],
        messages: &[message("Vector3", XYZ)],
    },
    FileSpec {
        name: "foxglove/Point3.proto",
        package: "foxglove",
        dependencies: &[],
        messages: &[message("Point3", XYZ)],
    },
    FileSpec {
        name: "foxglove/Quaternion.proto",
        package: "foxglove",
        dependencies: &[],
        messages: &[message(
            "Quaternion",
            &[
                single("x", 1, Ty::Double),
                single("y", 2, Ty::Double),
                single("z", 3, Ty::Double),
                single("w", 4, Ty::Double),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/Color.proto",
        package: "foxglove",
        dependencies: &[],
        messages: &[message(
            "Color",
            &[
                single("r", 1, Ty::Double),
                single("g", 2, Ty::Double),
                single("b", 3, Ty::Double),
                single("a", 4, Ty::Double),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/KeyValuePair.proto",
        package: "foxglove",
        dependencies: &[],
        messages: &[message(
            "KeyValuePair",
            &[single("key", 1, Ty::Str), single("value", 2, Ty::Str)],
        )],
    },
    FileSpec {
        name: "foxglove/Pose.proto",
        package: "foxglove",
        dependencies: &["foxglove/Quaternion.proto", "foxglove/Vector3.proto"],
        messages: &[message(
            "Pose",
            &[
                single("position", 1, VECTOR3),
                single("orientation", 2, Ty::Msg("foxglove.Quaternion")),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/FrameTransform.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Quaternion.proto",
            "foxglove/Vector3.proto",
            "google/protobuf/timestamp.proto",
        ],
        messages: &[message(
            "FrameTransform",
            &[
                single("timestamp", 1, Ty::Msg("google.protobuf.Timestamp")),
                single("parent_frame_id", 2, Ty::Str),
                single("child_frame_id", 3, Ty::Str),
                single("translation", 4, VECTOR3),
                single("rotation", 5, Ty::Msg("foxglove.Quaternion")),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/PoseInFrame.proto",
        package: "foxglove",
        dependencies: &["foxglove/Pose.proto", "google/protobuf/timestamp.proto"],
        messages: &[message(
            "PoseInFrame",
            &[
                single("timestamp", 1, Ty::Msg("google.protobuf.Timestamp")),
                single("frame_id", 2, Ty::Str),
                single("pose", 3, POSE),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/ArrowPrimitive.proto",
        package: "foxglove",
        dependencies: &["foxglove/Color.proto", "foxglove/Pose.proto"],
        messages: &[message(
            "ArrowPrimitive",
            &[
                single("pose", 1, POSE),
                single("shaft_length", 2, Ty::Double),
                single("shaft_diameter", 3, Ty::Double),
                single("head_length", 4, Ty::Double),
                single("head_diameter", 5, Ty::Double),
                single("color", 6, COLOR),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/CubePrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Pose.proto",
            "foxglove/Vector3.proto",
        ],
        messages: &[message(
            "CubePrimitive",
            &[
                single("pose", 1, POSE),
                single("size", 2, VECTOR3),
                single("color", 3, COLOR),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/SpherePrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Pose.proto",
            "foxglove/Vector3.proto",
        ],
        messages: &[message(
            "SpherePrimitive",
            &[
                single("pose", 1, POSE),
                single("size", 2, VECTOR3),
                single("color", 3, COLOR),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/CylinderPrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Pose.proto",
            "foxglove/Vector3.proto",
        ],
        messages: &[message(
            "CylinderPrimitive",
            &[
                single("pose", 1, POSE),
                single("size", 2, VECTOR3),
                single("bottom_scale", 3, Ty::Double),
                single("top_scale", 4, Ty::Double),
                single("color", 5, COLOR),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/LinePrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Point3.proto",
            "foxglove/Pose.proto",
        ],
        messages: &[MessageSpec {
            name: "LinePrimitive",
            fields: &[
                single("type", 1, Ty::Enum("foxglove.LinePrimitive.Type")),
                single("pose", 2, POSE),
                single("thickness", 3, Ty::Double),
                single("scale_invariant", 4, Ty::Bool),
                repeated("points", 5, POINT3),
                single("color", 6, COLOR),
                repeated("colors", 7, COLOR),
                repeated("indices", 8, Ty::Fixed32),
            ],
            enums: &[(
                "Type",
                &[("LINE_STRIP", 0), ("LINE_LOOP", 1), ("LINE_LIST", 2)],
            )],
        }],
    },
    FileSpec {
        name: "foxglove/TriangleListPrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Point3.proto",
            "foxglove/Pose.proto",
        ],
        messages: &[message(
            "TriangleListPrimitive",
            &[
                single("pose", 1, POSE),
                repeated("points", 2, POINT3),
                single("color", 3, COLOR),
                repeated("colors", 4, COLOR),
                repeated("indices", 5, Ty::Fixed32),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/TextPrimitive.proto",
        package: "foxglove",
        dependencies: &["foxglove/Color.proto", "foxglove/Pose.proto"],
        messages: &[message(
            "TextPrimitive",
            &[
                single("pose", 1, POSE),
                single("billboard", 2, Ty::Bool),
                single("font_size", 3, Ty::Double),
                single("scale_invariant", 4, Ty::Bool),
                single("color", 5, COLOR),
                single("text", 6, Ty::Str),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/ModelPrimitive.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/Color.proto",
            "foxglove/Pose.proto",
            "foxglove/Vector3.proto",
        ],
        messages: &[message(
            "ModelPrimitive",
            &[
                single("pose", 1, POSE),
                single("scale", 2, VECTOR3),
                single("color", 3, COLOR),
                single("override_color", 4, Ty::Bool),
                single("url", 5, Ty::Str),
                single("media_type", 6, Ty::Str),
                single("data", 7, Ty::Bytes),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/SceneEntity.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/ArrowPrimitive.proto",
            "foxglove/CubePrimitive.proto",
            "foxglove/CylinderPrimitive.proto",
            "foxglove/KeyValuePair.proto",
            "foxglove/LinePrimitive.proto",
            "foxglove/ModelPrimitive.proto",
            "foxglove/SpherePrimitive.proto",
            "foxglove/TextPrimitive.proto",
            "foxglove/TriangleListPrimitive.proto",
            "google/protobuf/duration.proto",
            "google/protobuf/timestamp.proto",
        ],
        messages: &[message(
            "SceneEntity",
            &[
                single("timestamp", 1, Ty::Msg("google.protobuf.Timestamp")),
                single("frame_id", 2, Ty::Str),
                single("id", 3, Ty::Str),
                single("lifetime", 4, Ty::Msg("google.protobuf.Duration")),
                single("frame_locked", 5, Ty::Bool),
                repeated("metadata", 6, Ty::Msg("foxglove.KeyValuePair")),
                repeated("arrows", 7, Ty::Msg("foxglove.ArrowPrimitive")),
                repeated("cubes", 8, Ty::Msg("foxglove.CubePrimitive")),
                repeated("spheres", 9, Ty::Msg("foxglove.SpherePrimitive")),
                repeated("cylinders", 10, Ty::Msg("foxglove.CylinderPrimitive")),
                repeated("lines", 11, Ty::Msg("foxglove.LinePrimitive")),
                repeated("triangles", 12, Ty::Msg("foxglove.TriangleListPrimitive")),
                repeated("texts", 13, Ty::Msg("foxglove.TextPrimitive")),
                repeated("models", 14, Ty::Msg("foxglove.ModelPrimitive")),
            ],
        )],
    },
    FileSpec {
        name: "foxglove/SceneEntityDeletion.proto",
        package: "foxglove",
        dependencies: &["google/protobuf/timestamp.proto"],
        messages: &[MessageSpec {
            name: "SceneEntityDeletion",
            fields: &[
                single("timestamp", 1, Ty::Msg("google.protobuf.Timestamp")),
                single("type", 2, Ty::Enum("foxglove.SceneEntityDeletion.Type")),
                single("id", 3, Ty::Str),
            ],
            enums: &[("Type", &[("MATCHING_ID", 0), ("ALL", 1)])],
        }],
    },
    FileSpec {
        name: "foxglove/SceneUpdate.proto",
        package: "foxglove",
        dependencies: &[
            "foxglove/SceneEntity.proto",
            "foxglove/SceneEntityDeletion.proto",
        ],
        messages: &[message(
            "SceneUpdate",
            &[
                repeated("deletions", 1, Ty::Msg("foxglove.SceneEntityDeletion")),
                repeated("entities", 2, Ty::Msg("foxglove.SceneEntity")),
            ],
        )],
    },
    // The log's own numeric messages (see `log::proto`). Units are in the field comments there.
    FileSpec {
        name: PATHFOLLOW_FILE,
        package: "pathfollow",
        dependencies: &[],
        messages: &[
            message("Vector3", XYZ),
            message(
                "Pose",
                &[
                    single("position", 1, PF_VECTOR3),
                    single("axis", 2, PF_VECTOR3),
                ],
            ),
            message(
                "ErrorState",
                &[
                    single("s", 1, Ty::Double),
                    single("d_y", 2, Ty::Double),
                    single("theta_de", 3, Ty::Double),
                    single("d_z", 4, Ty::Double),
                    single("theta_ie", 5, Ty::Double),
                ],
            ),
            message(
                "ChainedState",
                &[
                    single("x1", 1, Ty::Double),
                    single("x2", 2, Ty::Double),
                    single("x3", 3, Ty::Double),
                    single("x4", 4, Ty::Double),
                    single("x5", 5, Ty::Double),
                ],
            ),
            message(
                "ChainedInputs",
                &[
                    single("u1", 1, Ty::Double),
                    single("u2", 2, Ty::Double),
                    single("u3", 3, Ty::Double),
                ],
            ),
            message(
                "Saturation",
                &[
                    single("x", 1, Ty::Bool),
                    single("y", 2, Ty::Bool),
                    single("z", 3, Ty::Bool),
                ],
            ),
            message(
                "ControlStep",
                &[
                    single("measured", 1, PF_POSE),
                    single("truth", 2, PF_POSE),
                    single("error", 3, Ty::Msg("pathfollow.ErrorState")),
                    single("chained", 4, Ty::Msg("pathfollow.ChainedState")),
                    single("inputs", 5, Ty::Msg("pathfollow.ChainedInputs")),
                    single("omega_y", 6, Ty::Double),
                    single("omega_z", 7, Ty::Double),
                    single("desired_axis", 8, PF_VECTOR3),
                    single("field", 9, PF_VECTOR3),
                    single("status", 10, Ty::Uint32),
                ],
            ),
            message(
                "Sample",
                &[
                    single("truth", 1, PF_POSE),
                    single("field", 2, PF_VECTOR3),
                    single("currents", 3, PF_VECTOR3),
                    single("saturated", 4, Ty::Msg("pathfollow.Saturation")),
                ],
            ),
        ],
    },
    FileSpec {
        name: CHANNELS_FILE,
        package: "pathfollow",
        dependencies: &[],
        messages: &[message(
            "ChannelSample",
            &[
                repeated("currents", 1, Ty::Double),
                single("given_up_magnitude", 2, Ty::Bool),
                single("given_up_gradient", 3, Ty::Bool),
            ],
        )],
    },
];

/// protoc's default `json_name`: lowerCamelCase of the field name.
fn json_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut upper = false;
    for c in name.chars() {
        if c == '_' {
            upper = true;
        } else if upper {
            out.extend(c.to_uppercase());
            upper = false;
        } else {
            out.push(c);
        }
    }
    out
}

fn field_proto(&(name, number, ty, is_repeated): &FieldSpec) -> FieldDescriptorProto {
    let (kind, type_name) = match ty {
        Ty::Double => (Type::Double, None),
        Ty::Bool => (Type::Bool, None),
        Ty::Str => (Type::String, None),
        Ty::Bytes => (Type::Bytes, None),
        Ty::Fixed32 => (Type::Fixed32, None),
        Ty::Int64 => (Type::Int64, None),
        Ty::Int32 => (Type::Int32, None),
        Ty::Uint32 => (Type::Uint32, None),
        Ty::Msg(full) => (Type::Message, Some(std::format!(".{full}"))),
        Ty::Enum(full) => (Type::Enum, Some(std::format!(".{full}"))),
    };
    FieldDescriptorProto {
        name: Some(name.to_string()),
        number: Some(number),
        label: Some(if is_repeated {
            Label::Repeated
        } else {
            Label::Optional
        } as i32),
        r#type: Some(kind as i32),
        type_name,
        json_name: Some(json_name(name)),
        ..Default::default()
    }
}

fn message_proto(spec: &MessageSpec) -> DescriptorProto {
    DescriptorProto {
        name: Some(spec.name.to_string()),
        field: spec.fields.iter().map(field_proto).collect(),
        enum_type: spec
            .enums
            .iter()
            .map(|(name, values)| EnumDescriptorProto {
                name: Some(name.to_string()),
                value: values
                    .iter()
                    .map(|(value_name, number)| EnumValueDescriptorProto {
                        name: Some(value_name.to_string()),
                        number: Some(*number),
                        options: None,
                    })
                    .collect(),
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

fn file_proto(spec: &FileSpec) -> FileDescriptorProto {
    FileDescriptorProto {
        name: Some(spec.name.to_string()),
        package: Some(spec.package.to_string()),
        dependency: spec.dependencies.iter().map(|d| d.to_string()).collect(),
        message_type: spec.messages.iter().map(message_proto).collect(),
        syntax: Some("proto3".to_string()),
        ..Default::default()
    }
}

fn find(name: &str) -> Option<&'static FileSpec> {
    FILES.iter().find(|f| f.name == name)
}

/// Depth-first, dependencies before dependants, each file once (protoc's order).
fn collect(spec: &'static FileSpec, out: &mut Vec<&'static FileSpec>) {
    if out.iter().any(|f| f.name == spec.name) {
        return;
    }
    for dependency in spec.dependencies {
        // Every dependency named in the table is in the table (checked by a unit test).
        if let Some(dep) = find(dependency) {
            collect(dep, out);
        }
    }
    out.push(spec);
}

/// The `FileDescriptorSet` of the file `file` and its transitive imports, dependencies first.
pub(crate) fn file_descriptor_set(file: &str) -> FileDescriptorSet {
    let mut specs = Vec::new();
    if let Some(spec) = find(file) {
        collect(spec, &mut specs);
    }
    FileDescriptorSet {
        file: specs.into_iter().map(file_proto).collect(),
    }
}

/// The serialized `FileDescriptorSet` of `file`, as MCAP schema data.
pub(crate) fn schema_data(file: &str) -> Vec<u8> {
    file_descriptor_set(file).encode_to_vec()
}

/// The file (in the tables above) that defines each schema this crate writes.
pub(crate) fn file_of(schema_name: &str) -> Option<&'static str> {
    let (package, message) = schema_name.rsplit_once('.')?;
    FILES
        .iter()
        .find(|f| f.package == package && f.messages.iter().any(|m| m.name == message))
        .map(|f| f.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every import is in the table, and every field type is defined in the field's own file
    /// or in one it imports (transitively): what a descriptor pool checks when it loads them.
    #[test]
    fn every_type_is_defined_where_it_is_visible() {
        for file in FILES {
            for dependency in file.dependencies {
                assert!(find(dependency).is_some(), "{dependency} missing");
            }
            let mut visible = Vec::new();
            collect(file, &mut visible);
            for m in file.messages {
                for (_, _, ty, _) in m.fields {
                    if let Ty::Msg(t) | Ty::Enum(t) = ty {
                        let defined = visible.iter().any(|f| {
                            f.messages.iter().any(|msg| {
                                let full = std::format!("{}.{}", f.package, msg.name);
                                *t == full
                                    || msg
                                        .enums
                                        .iter()
                                        .any(|(e, _)| *t == std::format!("{full}.{e}"))
                            })
                        });
                        assert!(defined, "{t} is not visible from {}", file.name);
                    }
                }
            }
        }
    }

    #[test]
    fn json_names_follow_protoc() {
        assert_eq!(json_name("parent_frame_id"), "parentFrameId");
        assert_eq!(json_name("x"), "x");
        assert_eq!(json_name("theta_de"), "thetaDe");
    }
}
