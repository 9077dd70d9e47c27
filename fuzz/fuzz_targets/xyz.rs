#![no_main]
//! XYZ / TXT / CSV columns (header detection, delimiters, extra columns), read as `.csv` and with
//! format detection.
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    wellbim_fuzz::read_bytes(data, "csv", Format::Xyz, true);
});
