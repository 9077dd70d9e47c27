#![no_main]
//! Leica PTS text (count lines and `x y z [i] [r g b]` records).
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    wellbim_fuzz::read_bytes(data, "pts", Format::Pts, false);
});
