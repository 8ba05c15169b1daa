//! The benchmarks' inputs come from the test crate's generators, so that tests and
//! benchmarks run on the same meshes.

pub use meshmorph_tests::hex_block;
