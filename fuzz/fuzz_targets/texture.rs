#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let path = phong_fuzz::scratch("input.png", data);
    let _ = phong::load::texture(&path);
});
