#![no_main]
//! PLY, ascii: the input is everything after `ply\nformat ascii 1.0\n` (the rest of the header and
//! the body), so the fuzzer spends its time on header lines and vertex records.
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    let mut f = b"ply\nformat ascii 1.0\n".to_vec();
    f.extend_from_slice(data);
    wellbim_fuzz::read_bytes(&f, "ply", Format::Ply, false);
});
