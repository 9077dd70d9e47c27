#![no_main]
//! ASTM E57 (file header, paged CRC'd sections, XML, compressed vector binary sections).
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    wellbim_fuzz::read_bytes(data, "e57", Format::E57, false);
});
