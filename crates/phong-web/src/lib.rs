//! phong on a web page: the viewer's [`phong_view::App`], unchanged, on a
//! canvas (eframe's web runner, WebGL2 through glow), the renderer compiled
//! to WebAssembly.
//!
//! The page (web/index.html) starts it with [`start`], hands it files with
//! [`open_files`] (picked, dropped or fetched: the page reads them, the
//! viewer loads them from memory through `phong::load::InMemory`), and reads
//! its state from attributes on `<body>`, for people and for tests:
//!
//! | attribute | value |
//! |---|---|
//! | `data-phong-ready` | `1` once the first image is shown |
//! | `data-phong-sha256` | SHA-256 of the image's PNG bytes (what `phong render` would write) |
//! | `data-phong-size` | `WxH` of the image |
//! | `data-phong-ms` | milliseconds the last frame took to render |
//! | `data-phong-message` | the viewer's last message (a file opened, a one-line error) |
//! | `data-phong-error` | the one-line error of a file that did not open, else absent |
//!
//! The page's address may say what to show first:
//! `?scene=demo&width=640&height=360` (the built-in demo at that size; the
//! default) and `&bench=N` (render for half a second, then N frames, and
//! put their median time in `data-phong-ms`).

#[cfg(target_arch = "wasm32")]
mod page;

#[cfg(target_arch = "wasm32")]
pub use page::*;
