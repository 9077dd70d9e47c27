#![no_main]
//! LAZ (LASzip VLR, chunk table, arithmetic decoder), forced and detected.
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    wellbim_fuzz::read_bytes(data, "laz", Format::Laz, true);
});
