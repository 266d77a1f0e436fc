//! The robots a process knows by name, and how a request names one.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::model_file::RobotFile;
use crate::model::Robot;

/// Name of the built-in machine, the default everywhere.
pub const DEFAULT_ROBOT: &str = "paper";

/// A request's `robot` field: a name, or a whole robot inline.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RobotRef {
    /// A robot the process knows ("paper" is built in).
    Name(String),
    /// A robot file's contents, for this request only.
    Inline(Box<RobotFile>),
}

// By hand rather than `#[serde(untagged)]`, so that an error inside an inline robot keeps its
// message and field path (`robot.legs[2].rail_end: invalid length 2, ...`).
impl<'de> Deserialize<'de> for RobotRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = RobotRef;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a robot name or an inline robot object")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<RobotRef, E> {
                Ok(RobotRef::Name(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<RobotRef, A::Error> {
                let file = RobotFile::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(RobotRef::Inline(Box::new(file)))
            }
        }
        d.deserialize_any(V)
    }
}

impl Default for RobotRef {
    fn default() -> Self {
        Self::Name(DEFAULT_ROBOT.into())
    }
}

/// Robots by name.
#[derive(Debug, Clone)]
pub struct Robots {
    by_name: BTreeMap<String, Arc<Robot>>,
}

impl Default for Robots {
    fn default() -> Self {
        Self::builtin()
    }
}

impl Robots {
    /// Just the built-in "paper" machine.
    pub fn builtin() -> Self {
        let mut by_name = BTreeMap::new();
        by_name.insert(DEFAULT_ROBOT.to_string(), Arc::new(Robot::paper()));
        Self { by_name }
    }

    /// Adds (or replaces) a robot under its own name.
    pub fn insert(&mut self, robot: Robot) {
        self.by_name.insert(robot.name().to_string(), Arc::new(robot));
    }

    /// Adds a robot under its own name, refusing a name already known (the built-in "paper"
    /// included): a robot file cannot silently replace another machine.
    pub fn add(&mut self, robot: Robot) -> Result<(), ApiError> {
        if self.by_name.contains_key(robot.name()) {
            let builtin = if robot.name() == DEFAULT_ROBOT { " (the built-in machine)" } else { "" };
            return Err(ApiError::invalid(
                "name",
                format!(
                    "a robot named {:?}{builtin} is already known; names must be unique: give this file another name",
                    robot.name()
                ),
            ));
        }
        self.insert(robot);
        Ok(())
    }

    /// A robot by name.
    pub fn get(&self, name: &str) -> Option<Arc<Robot>> {
        self.by_name.get(name).cloned()
    }

    /// Names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.by_name.keys().map(String::as_str)
    }

    /// The robot a request refers to; errors name the field `robot`.
    pub fn resolve(&self, r: &RobotRef) -> Result<Arc<Robot>, ApiError> {
        match r {
            RobotRef::Name(name) => self.get(name).ok_or_else(|| {
                ApiError::not_found(
                    "robot",
                    format!(
                        "no robot named {name:?}; known robots: {}",
                        self.names().collect::<Vec<_>>().join(", ")
                    ),
                )
            }),
            RobotRef::Inline(file) => Ok(Arc::new(file.to_robot().map_err(|e| e.within("robot"))?)),
        }
    }
}
