#![no_main]
//! PLY, binary: the first input byte picks the byte order, the rest follows
//! `ply\nformat binary_{little,big}_endian 1.0\n` (the rest of the header and the body).
use libfuzzer_sys::fuzz_target;
use wellbim::io::Format;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else { return };
    let mut f = if sel & 1 == 0 {
        b"ply\nformat binary_little_endian 1.0\n".to_vec()
    } else {
        b"ply\nformat binary_big_endian 1.0\n".to_vec()
    };
    f.extend_from_slice(rest);
    wellbim_fuzz::read_bytes(&f, "ply", Format::Ply, false);
});
