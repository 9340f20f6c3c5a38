//! A thin in-memory MCAP writer: channels by topic, ROS 2 or Foxglove
//! schemas, bytes out at the end (the CLI writes them atomically).

use super::{foxglove, ros2};
use crate::scene::error::SceneError;
use std::collections::BTreeMap;
use std::io::Cursor;

/// An MCAP being written to memory.
pub struct McapOut {
    writer: mcap::Writer<Cursor<Vec<u8>>>,
    sequence: u32,
}

fn mcap_err(e: mcap::McapError) -> SceneError {
    SceneError::invalid(format!("writing MCAP: {e}"))
}

impl McapOut {
    /// `profile` is `ros2` for rosbag2 files, `` for Foxglove JSON files.
    pub fn new(profile: &str) -> Result<Self, SceneError> {
        let writer = mcap::WriteOptions::new()
            .profile(profile)
            .library("copac")
            .compression(None)
            .create(Cursor::new(Vec::new()))
            .map_err(mcap_err)?;
        Ok(McapOut {
            writer,
            sequence: 0,
        })
    }

    /// A `cdr` channel whose schema is a supported ROS 2 type.
    pub fn ros2_channel(&mut self, topic: &str, type_name: &str) -> Result<u16, SceneError> {
        let text = ros2::schema_text(type_name)
            .ok_or_else(|| SceneError::invalid(format!("no schema for {type_name}")))?;
        let schema = self
            .writer
            .add_schema(type_name, "ros2msg", text.as_bytes())
            .map_err(mcap_err)?;
        self.writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .map_err(mcap_err)
    }

    /// A `json` channel with a JSON Schema named `type_name`.
    pub fn json_channel(
        &mut self,
        topic: &str,
        type_name: &str,
        fields: &[&str],
    ) -> Result<u16, SceneError> {
        let text = foxglove::schema_text(type_name, fields);
        let schema = self
            .writer
            .add_schema(type_name, "jsonschema", text.as_bytes())
            .map_err(mcap_err)?;
        self.writer
            .add_channel(schema, topic, "json", &BTreeMap::new())
            .map_err(mcap_err)
    }

    /// A channel with the same topic, schema and encoding as `channel` of
    /// another file (for copying recordings).
    pub fn copy_channel(&mut self, channel: &mcap::Channel) -> Result<u16, SceneError> {
        let schema = match &channel.schema {
            Some(s) => self
                .writer
                .add_schema(&s.name, &s.encoding, &s.data)
                .map_err(mcap_err)?,
            None => 0,
        };
        self.writer
            .add_channel(
                schema,
                &channel.topic,
                &channel.message_encoding,
                &channel.metadata,
            )
            .map_err(mcap_err)
    }

    /// One message at `time_ns` (log and publish time).
    pub fn write(&mut self, channel: u16, time_ns: u64, data: &[u8]) -> Result<(), SceneError> {
        self.sequence += 1;
        self.writer
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: channel,
                    sequence: self.sequence,
                    log_time: time_ns,
                    publish_time: time_ns,
                },
                data,
            )
            .map_err(mcap_err)
    }

    /// Finishes the file (summary, footer) and returns its bytes.
    pub fn finish(mut self) -> Result<Vec<u8>, SceneError> {
        self.writer.finish().map_err(mcap_err)?;
        Ok(self.writer.into_inner().into_inner())
    }
}
