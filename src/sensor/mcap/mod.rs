//! MCAP input and output: ROS 2 (CDR) and Foxglove (JSON) codecs, the
//! recording reader, image decoding, and the transform tree.

pub mod cdr;
pub mod foxglove;
pub mod images;
pub mod messages;
pub mod reader;
pub mod ros2;
pub mod tf;
pub mod writer;
