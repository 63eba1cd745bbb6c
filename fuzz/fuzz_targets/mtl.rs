#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| phong_fuzz::load_mtl(data));
