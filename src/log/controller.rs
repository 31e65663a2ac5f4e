//! `/controller`: the values a law logs per agent ([`FormationController::logged_names`]),
//! under a protobuf schema built at run time from those names, so Foxglove
//! and Python see named fields (`/controller.agents[0].sigma.x`).
//!
//! The schema of a law `nftsm` logging `["gain", "sigma.x", "sigma.y"]`:
//!
//! ```proto
//! syntax = "proto2";
//! package nsbsim.controller.nftsm;
//! message Controller { optional double t = 1; repeated Agent agents = 2; }
//! message Agent {
//!   optional float gain = 1;
//!   optional Sigma sigma = 2;
//!   message Sigma { optional float x = 1; optional float y = 2; }
//! }
//! ```
//!
//! Field numbers follow the names' order; every field is written, zeros
//! too, so each agent's message has one layout (proto2, so a field's
//! presence is kept by a decoder that writes the message again).
//!
//! [`FormationController::logged_names`]: crate::control::FormationController::logged_names

use prost::encoding::{self, WireType};
use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

use crate::control::{check_logged_names, LoggedNameError};

/// The schema's message, in its package (`nsbsim.controller.<law>.Controller`).
const MESSAGE: &str = "Controller";
const AGENT: &str = "Agent";

/// One field of `Agent`: a value (`members` empty) or a group of values.
#[derive(Debug, Clone, PartialEq)]
struct Field {
    name: String,
    members: Vec<String>,
}

/// The `/controller` schema of one law: its names, grouped into fields.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSchema {
    law: String,
    names: Vec<String>,
    fields: Vec<Field>,
}

/// `law` as a protobuf package component: ASCII lowercase letters, digits
/// and `_`, anything else `_`, and `_` before a leading digit.
fn package_part(law: &str) -> String {
    let mut s: String = law
        .chars()
        .map(|c| match c.to_ascii_lowercase() {
            c @ ('a'..='z' | '0'..='9' | '_') => c,
            _ => '_',
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// `sigma` → `Sigma`: a nested message's type name (field names are
/// lowercase, so a type never shadows a field).
fn type_name(group: &str) -> String {
    let mut c = group.chars();
    c.next().map_or(String::new(), |f| {
        f.to_ascii_uppercase().to_string() + c.as_str()
    })
}

fn float(name: &str, number: i32) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(Label::Optional.into()),
        r#type: Some(Type::Float.into()),
        json_name: Some(name.into()),
        ..Default::default()
    }
}

fn message_field(name: &str, number: i32, label: Label, type_name: String) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number),
        label: Some(label.into()),
        r#type: Some(Type::Message.into()),
        type_name: Some(type_name),
        json_name: Some(name.into()),
        ..Default::default()
    }
}

impl ControllerSchema {
    /// The schema of `law`'s values `names`; `Err` for names the seam's rule
    /// refuses ([`check_logged_names`]).
    pub fn new(law: &str, names: &[&str]) -> Result<ControllerSchema, LoggedNameError> {
        check_logged_names(names)?;
        let mut fields: Vec<Field> = Vec::new();
        for name in names {
            match name.split_once('.') {
                Some((group, member)) => match fields.last_mut() {
                    Some(f) if f.name == group && !f.members.is_empty() => {
                        f.members.push(member.into())
                    }
                    _ => fields.push(Field {
                        name: group.into(),
                        members: vec![member.into()],
                    }),
                },
                None => fields.push(Field {
                    name: (*name).into(),
                    members: Vec::new(),
                }),
            }
        }
        Ok(ControllerSchema {
            law: law.into(),
            names: names.iter().map(|n| n.to_string()).collect(),
            fields,
        })
    }

    /// The law's name.
    pub fn law(&self) -> &str {
        &self.law
    }

    /// The values per agent, in the law's order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// `nsbsim.controller.<law>`.
    pub fn package(&self) -> String {
        format!("nsbsim.controller.{}", package_part(&self.law))
    }

    /// The schema record's name: the message's full name.
    pub fn schema_name(&self) -> String {
        format!("{}.{MESSAGE}", self.package())
    }

    /// The encoded `FileDescriptorSet` of the schema (one file, no imports).
    pub fn descriptor_set(&self) -> Vec<u8> {
        let package = self.package();
        let agent_type = format!(".{package}.{AGENT}");
        let (mut agent_fields, mut nested) = (Vec::new(), Vec::new());
        for (f, number) in self.fields.iter().zip(1..) {
            if f.members.is_empty() {
                agent_fields.push(float(&f.name, number));
            } else {
                let ty = type_name(&f.name);
                nested.push(DescriptorProto {
                    name: Some(ty.clone()),
                    field: f
                        .members
                        .iter()
                        .zip(1..)
                        .map(|(m, k)| float(m, k))
                        .collect(),
                    ..Default::default()
                });
                let full = format!("{agent_type}.{ty}");
                agent_fields.push(message_field(&f.name, number, Label::Optional, full));
            }
        }
        let t = FieldDescriptorProto {
            name: Some("t".into()),
            number: Some(1),
            label: Some(Label::Optional.into()),
            r#type: Some(Type::Double.into()),
            json_name: Some("t".into()),
            ..Default::default()
        };
        let file = FileDescriptorProto {
            name: Some(format!("{}.proto", package.replace('.', "/"))),
            package: Some(package),
            message_type: vec![
                DescriptorProto {
                    name: Some(MESSAGE.into()),
                    field: vec![t, message_field("agents", 2, Label::Repeated, agent_type)],
                    ..Default::default()
                },
                DescriptorProto {
                    name: Some(AGENT.into()),
                    field: agent_fields,
                    nested_type: nested,
                    ..Default::default()
                },
            ],
            // proto2: every field has presence, so what a generic decoder
            // reads (and writes again) keeps the zeros this log writes.
            syntax: Some("proto2".into()),
            ..Default::default()
        };
        FileDescriptorSet { file: vec![file] }.encode_to_vec()
    }

    /// One agent's message length for `values` (one per name).
    fn agent_len(&self, values: &[f64]) -> usize {
        let mut at = 0;
        let mut len = 0;
        for (f, tag) in self.fields.iter().zip(1u32..) {
            if f.members.is_empty() {
                len += encoding::float::encoded_len(tag, &(values[at] as f32));
                at += 1;
            } else {
                let inner = group_len(&values[at..at + f.members.len()]);
                len += encoding::key_len(tag) + encoding::encoded_len_varint(inner as u64) + inner;
                at += f.members.len();
            }
        }
        len
    }

    /// `/controller`'s message at `t` for `values`, `names().len()` per agent,
    /// agent after agent, into `buf` (cleared first). f64 → f32 rounds to nearest.
    pub fn encode(&self, t: f64, values: &[f64], buf: &mut Vec<u8>) {
        buf.clear();
        encoding::double::encode(1, &t, buf);
        let width = self.names.len();
        for agent in values.chunks_exact(width) {
            encoding::encode_key(2, WireType::LengthDelimited, buf);
            encoding::encode_varint(self.agent_len(agent) as u64, buf);
            let mut at = 0;
            for (f, tag) in self.fields.iter().zip(1u32..) {
                if f.members.is_empty() {
                    encoding::float::encode(tag, &(agent[at] as f32), buf);
                    at += 1;
                    continue;
                }
                let members = &agent[at..at + f.members.len()];
                encoding::encode_key(tag, WireType::LengthDelimited, buf);
                encoding::encode_varint(group_len(members) as u64, buf);
                for (v, k) in members.iter().zip(1u32..) {
                    encoding::float::encode(k, &(*v as f32), buf);
                }
                at += f.members.len();
            }
        }
    }
}

/// A group's message length: its members as floats, numbered from 1.
fn group_len(members: &[f64]) -> usize {
    members
        .iter()
        .zip(1u32..)
        .map(|(v, k)| encoding::float::encoded_len(k, &(*v as f32)))
        .sum()
}

/// `/controller` as a log holds it: the law's values by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ControllerLog {
    /// The law (the channel's `law` metadata).
    pub law: String,
    /// The values per agent, in the order of the file's own schema.
    pub names: Vec<String>,
    /// One per `/controller` message, in log order.
    pub ticks: Vec<ControllerTick>,
}

/// One `/controller` message: `names.len()` values per agent, agent after
/// agent, widened from the wire's f32 (exactly).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ControllerTick {
    pub t: f64,
    pub values: Vec<f64>,
}

impl ControllerLog {
    /// Where `name` is among each agent's values.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// Agent `agent`'s value `name` in tick `tick` (an index of `ticks`).
    pub fn value(&self, tick: usize, agent: usize, name: &str) -> Option<f64> {
        let j = self.index(name)?;
        let t = self.ticks.get(tick)?;
        t.values.get(agent * self.names.len() + j).copied()
    }

    /// The norm of the 2-vector `group` (`group.x`, `group.y`) of every
    /// agent in one tick: `None` when the law logs no such pair.
    pub fn norms<'a>(
        &self,
        tick: &'a ControllerTick,
        group: &str,
    ) -> Option<impl Iterator<Item = f64> + 'a> {
        let x = self.index(&format!("{group}.x"))?;
        let y = self.index(&format!("{group}.y"))?;
        let width = self.names.len();
        Some(
            tick.values
                .chunks_exact(width)
                .map(move |v| v[x].hypot(v[y])),
        )
    }
}

/// How a log's own `/controller` schema places each value: from the
/// schema record's descriptor set, so a reader needs nothing but the file.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ControllerDecoder {
    /// `name` (`group.field` or `field`) per value, in the Agent's field order.
    pub names: Vec<String>,
    /// Agent field number → (value index, or for a group: member number → value index).
    slots: Vec<(u32, Slot)>,
}

#[derive(Debug, Clone, PartialEq)]
enum Slot {
    Value(usize),
    Group(Vec<(u32, usize)>),
}

impl ControllerDecoder {
    /// The decoder of the schema `name` whose descriptor set is `data`.
    pub(crate) fn new(name: &str, data: &[u8]) -> Result<ControllerDecoder, String> {
        let set = FileDescriptorSet::decode(data).map_err(|e| e.to_string())?;
        let (package, message) = name
            .rsplit_once('.')
            .ok_or("a schema name without a package")?;
        let file = set
            .file
            .iter()
            .find(|f| f.package() == package)
            .ok_or_else(|| format!("no file of package {package} in the schema"))?;
        let find = |n: &str| file.message_type.iter().find(|m| m.name() == n);
        let top = find(message).ok_or_else(|| format!("no message {message}"))?;
        let agents = top
            .field
            .iter()
            .find(|f| f.number() == 2)
            .ok_or("no agents field")?;
        let agent_name = agents.type_name().rsplit('.').next().unwrap_or_default();
        let agent = find(agent_name).ok_or_else(|| format!("no message {agent_name}"))?;
        let (mut names, mut slots) = (Vec::new(), Vec::new());
        for f in &agent.field {
            let slot = if f.r#type() == Type::Message {
                let ty = f.type_name().rsplit('.').next().unwrap_or_default();
                let nested = agent
                    .nested_type
                    .iter()
                    .find(|n| n.name() == ty)
                    .ok_or_else(|| format!("no nested message {ty}"))?;
                let members = nested.field.iter().map(|m| {
                    names.push(format!("{}.{}", f.name(), m.name()));
                    (m.number() as u32, names.len() - 1)
                });
                Slot::Group(members.collect())
            } else {
                names.push(f.name().to_string());
                Slot::Value(names.len() - 1)
            };
            slots.push((f.number() as u32, slot));
        }
        Ok(ControllerDecoder { names, slots })
    }

    /// One message: `t` and the values, `names.len()` per agent, agent after agent.
    pub(crate) fn decode(&self, mut buf: &[u8]) -> Result<(f64, Vec<f64>), String> {
        let e = |e: prost::DecodeError| e.to_string();
        let ctx = encoding::DecodeContext::default;
        let (mut t, mut values) = (0.0, Vec::new());
        while !buf.is_empty() {
            let (tag, wire) = encoding::decode_key(&mut buf).map_err(e)?;
            match tag {
                1 => encoding::double::merge(wire, &mut t, &mut buf, ctx()).map_err(e)?,
                2 => {
                    let len = encoding::decode_varint(&mut buf).map_err(e)? as usize;
                    let agent = buf.get(..len).ok_or("an agent past the message's end")?;
                    let start = values.len();
                    values.resize(start + self.names.len(), 0.0);
                    self.agent(agent, &mut values[start..])?;
                    buf = &buf[len..];
                }
                _ => encoding::skip_field(wire, tag, &mut buf, ctx()).map_err(e)?,
            }
        }
        Ok((t, values))
    }

    fn agent(&self, mut buf: &[u8], out: &mut [f64]) -> Result<(), String> {
        let e = |e: prost::DecodeError| e.to_string();
        let ctx = encoding::DecodeContext::default;
        let float = |wire, buf: &mut &[u8]| -> Result<f64, String> {
            let mut x = 0f32;
            encoding::float::merge(wire, &mut x, buf, ctx()).map_err(e)?;
            Ok(x.into())
        };
        while !buf.is_empty() {
            let (tag, wire) = encoding::decode_key(&mut buf).map_err(e)?;
            match self.slots.iter().find(|(n, _)| *n == tag).map(|s| &s.1) {
                Some(Slot::Value(i)) => out[*i] = float(wire, &mut buf)?,
                Some(Slot::Group(members)) => {
                    let len = encoding::decode_varint(&mut buf).map_err(e)? as usize;
                    let mut group = buf.get(..len).ok_or("a group past the agent's end")?;
                    buf = &buf[len..];
                    while !group.is_empty() {
                        let (k, wire) = encoding::decode_key(&mut group).map_err(e)?;
                        match members.iter().find(|(m, _)| *m == k) {
                            Some((_, i)) => out[*i] = float(wire, &mut group)?,
                            None => encoding::skip_field(wire, k, &mut group, ctx()).map_err(e)?,
                        }
                    }
                }
                None => encoding::skip_field(wire, tag, &mut buf, ctx()).map_err(e)?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 5] = ["gain", "sigma.x", "sigma.y", "theta.mass", "barrier_min"];

    #[test]
    fn names_become_values_and_nested_groups_numbered_in_their_order() {
        let s = ControllerSchema::new("NSB-law 2", &NAMES).unwrap();
        assert_eq!(s.schema_name(), "nsbsim.controller.nsb_law_2.Controller");
        let set = FileDescriptorSet::decode(&*s.descriptor_set()).unwrap();
        let file = &set.file[0];
        assert_eq!(file.package(), "nsbsim.controller.nsb_law_2");
        assert_eq!(file.syntax(), "proto2");
        let top = &file.message_type[0];
        assert_eq!(top.name(), "Controller");
        let top_fields: Vec<_> = top
            .field
            .iter()
            .map(|f| (f.name(), f.number(), f.r#type(), f.label()))
            .collect();
        assert_eq!(
            top_fields,
            [
                ("t", 1, Type::Double, Label::Optional),
                ("agents", 2, Type::Message, Label::Repeated)
            ]
        );
        assert_eq!(
            top.field[1].type_name(),
            ".nsbsim.controller.nsb_law_2.Agent"
        );
        let agent = &file.message_type[1];
        let fields: Vec<_> = agent
            .field
            .iter()
            .map(|f| (f.name(), f.number(), f.r#type(), f.type_name()))
            .collect();
        assert_eq!(
            fields,
            [
                ("gain", 1, Type::Float, ""),
                (
                    "sigma",
                    2,
                    Type::Message,
                    ".nsbsim.controller.nsb_law_2.Agent.Sigma"
                ),
                (
                    "theta",
                    3,
                    Type::Message,
                    ".nsbsim.controller.nsb_law_2.Agent.Theta"
                ),
                ("barrier_min", 4, Type::Float, ""),
            ]
        );
        let sigma: Vec<_> = agent.nested_type[0]
            .field
            .iter()
            .map(|f| (f.name(), f.number(), f.r#type()))
            .collect();
        assert_eq!(sigma, [("x", 1, Type::Float), ("y", 2, Type::Float)]);
        assert_eq!(agent.nested_type[1].field[0].name(), "mass");
    }

    #[test]
    fn bad_names_and_split_groups_are_refused() {
        assert!(matches!(
            ControllerSchema::new("x", &["sigma.x", "gain", "sigma.y"]),
            Err(LoggedNameError::GroupSplit { .. })
        ));
        assert!(matches!(
            ControllerSchema::new("x", &["Sigma"]),
            Err(LoggedNameError::NotIdentifier(_))
        ));
        assert!(matches!(
            ControllerSchema::new("x", &["a.b.c"]),
            Err(LoggedNameError::NotIdentifier(_))
        ));
    }

    #[test]
    fn a_message_is_the_wire_format_field_by_field_zeros_included() {
        let s = ControllerSchema::new("t", &["gain", "sigma.x", "sigma.y"]).unwrap();
        let mut buf = Vec::new();
        s.encode(0.5, &[2.0, 0.0, -1.5], &mut buf);
        // Written out from the wire format's rules (not by prost): tag 1
        // double (0x09) 0.5; tag 2 length-delimited (0x12), 17 bytes: tag 1
        // float (0x0d) 2.0, tag 2 length-delimited (0x12) 10 bytes: tag 1
        // float 0.0 (written, not skipped), tag 2 float (0x15) -1.5.
        let mut want = vec![0x09];
        want.extend(0.5f64.to_le_bytes());
        want.extend([0x12, 17, 0x0d]);
        want.extend(2.0f32.to_le_bytes());
        want.extend([0x12, 10, 0x0d]);
        want.extend(0.0f32.to_le_bytes());
        want.push(0x15);
        want.extend((-1.5f32).to_le_bytes());
        assert_eq!(buf, want);
    }

    #[test]
    fn the_decoder_reads_values_back_by_the_files_own_schema() {
        let s = ControllerSchema::new("nftsm", &NAMES).unwrap();
        let d = ControllerDecoder::new(&s.schema_name(), &s.descriptor_set()).unwrap();
        assert_eq!(d.names, NAMES);
        let values = [1.0, 0.1, -0.2, 1.5, 1e-3, 2.0, 0.0, 0.0, -7.25, 3.0];
        let mut buf = Vec::new();
        s.encode(1.25, &values, &mut buf);
        let (t, back) = d.decode(&buf).unwrap();
        assert_eq!(t, 1.25);
        let f32s: Vec<f64> = values.iter().map(|&v| f64::from(v as f32)).collect();
        assert_eq!(back, f32s);
    }
}
