//! CDR as DDS and rosbag2 carry it: a 4-byte encapsulation header, then the
//! message. One place encodes and decodes, for the bag writer, the
//! recorder and the replay alike.

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Encapsulation header: CDR, little endian, no options.
pub const HEADER_LE: [u8; 4] = [0, 1, 0, 0];

/// Why bytes could not be turned into a message, or back.
#[derive(Debug)]
pub enum CdrError {
    /// Fewer than the 4 bytes of the encapsulation header.
    NoHeader,
    /// The bytes after the header do not hold the message.
    Malformed(cdr_encoding::Error),
}

impl std::fmt::Display for CdrError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CdrError::NoHeader => write!(f, "a CDR message needs its 4-byte header"),
            CdrError::Malformed(e) => write!(f, "undecodable CDR: {e}"),
        }
    }
}

impl std::error::Error for CdrError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CdrError::NoHeader => None,
            CdrError::Malformed(e) => Some(e),
        }
    }
}

/// `msg` as little-endian CDR with its header.
pub fn encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut data = Vec::new();
    encode_into(msg, &mut data)?;
    Ok(data)
}

/// [`encode`] into `data` (cleared first), reusing its allocation: a
/// writer of many messages encodes them all into one buffer.
pub fn encode_into<T: Serialize>(msg: &T, data: &mut Vec<u8>) -> Result<(), CdrError> {
    data.clear();
    data.extend_from_slice(&HEADER_LE);
    // The body's alignment counts from its own start, after the header.
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut *data, msg).map_err(CdrError::Malformed)
}

/// The message in `data` (CDR with its header, either byte order).
pub fn decode<T: DeserializeOwned>(data: &[u8]) -> Result<T, CdrError> {
    if data.len() < 4 {
        return Err(CdrError::NoHeader);
    }
    let (msg, _) = match data[1] {
        1 => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&data[4..]),
        _ => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(&data[4..]),
    }
    .map_err(CdrError::Malformed)?;
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LightReading;

    #[test]
    fn a_message_round_trips_and_short_input_is_refused() {
        let m = LightReading { tick: 7, light: 0.25 };
        let data = encode(&m).unwrap();
        assert_eq!(&data[..4], &HEADER_LE);
        assert_eq!(decode::<LightReading>(&data).unwrap(), m);
        let mut reused = vec![9; 40];
        encode_into(&m, &mut reused).unwrap();
        assert_eq!(reused, data, "encoding into a used buffer gives the same bytes");
        assert!(matches!(decode::<LightReading>(&data[..2]), Err(CdrError::NoHeader)));
        assert!(matches!(decode::<LightReading>(&data[..8]), Err(CdrError::Malformed(_))));
    }
}
