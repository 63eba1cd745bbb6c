#![no_main]
// GLB: the JSON, its buffers and images in one file (a .gltf with external
// buffers reaches the same code once the files are read).
libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    // JSON text goes in as .gltf, anything else as .glb
    let name = if data.first() == Some(&b'{') { "input.gltf" } else { "input.glb" };
    phong_fuzz::load_and_render(name, data)
});
