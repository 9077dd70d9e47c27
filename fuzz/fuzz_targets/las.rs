#![no_main]
//! LAS 1.0–1.4 (header, VLRs, EVLRs, extra bytes, every point format), forced and detected.
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    wellbim_fuzz::read_bytes(data, "las", Format::Las, true);
});
