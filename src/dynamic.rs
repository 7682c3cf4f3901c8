//! Decoding any handsync payload by its protobuf type name, with the schema compiled into
//! `handsync-proto` (prost-reflect): what `bus echo` prints and what recordings carry.

use prost_reflect::{DescriptorPool, DynamicMessage};
use std::sync::OnceLock;

/// The pool of every handsync message descriptor.
pub fn pool() -> &'static DescriptorPool {
    static POOL: OnceLock<DescriptorPool> = OnceLock::new();
    POOL.get_or_init(|| {
        DescriptorPool::decode(handsync_proto::FILE_DESCRIPTOR_SET)
            .expect("the descriptor set compiled into handsync-proto is valid")
    })
}

/// Decodes `bytes` as the message `type_name` (e.g. `handsync.v1.JointState`).
pub fn decode(type_name: &str, bytes: &[u8]) -> Result<DynamicMessage, String> {
    let desc = pool()
        .get_message_by_name(type_name)
        .ok_or_else(|| format!("unknown message type {type_name}"))?;
    DynamicMessage::decode(desc, bytes).map_err(|e| e.to_string())
}

/// The message as one line of JSON (proto3 JSON mapping).
pub fn to_json(m: &DynamicMessage) -> String {
    serde_json::to_string(m).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

/// The message in protobuf text format, on one line.
pub fn to_text(m: &DynamicMessage) -> String {
    m.to_text_format()
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn decodes_typed_messages_dynamically() {
        let js = handsync_proto::JointState {
            position: vec![0.5; 16],
            velocity: vec![0.0; 16],
            header: Some(handsync_proto::Header {
                sequence: 9,
                ..Default::default()
            }),
            ..Default::default()
        };
        let m = decode("handsync.v1.JointState", &js.encode_to_vec()).unwrap();
        let j = to_json(&m);
        assert!(j.contains("\"sequence\":\"9\""), "{j}");
        assert!(to_text(&m).contains("position:"));
        assert!(decode("handsync.v1.Nope", &[]).is_err());
        assert!(decode("handsync.v1.JointState", &[0xff, 0xff]).is_err());
    }
}
