//! SIGINT and SIGTERM: the program stops at once (exit status 130), and
//! first removes the temporary image file if one is being written, so an
//! interrupted run leaves the output folder as it was.
//!
//! The handler may only call async-signal-safe functions: it reads the
//! temporary file's name from an atomic pointer set before the file is
//! created, `unlink`s it and `_exit`s.

use std::path::Path;

#[cfg(unix)]
mod imp {
    use std::ffi::{c_char, CString};
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;
    use std::sync::atomic::{AtomicPtr, Ordering};

    /// The temporary file being written, or null.
    static TEMP: AtomicPtr<c_char> = AtomicPtr::new(std::ptr::null_mut());

    extern "C" fn on_signal(_: libc::c_int) {
        let p = TEMP.load(Ordering::SeqCst);
        // SAFETY: `p` is null or a CString leaked by `set` and only freed
        // after being swapped out of TEMP; unlink and _exit are
        // async-signal-safe.
        unsafe {
            if !p.is_null() {
                libc::unlink(p);
            }
            libc::_exit(130);
        }
    }

    pub fn install() {
        // SAFETY: installs a handler that only does async-signal-safe work.
        unsafe {
            let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::signal(libc::SIGINT, handler);
            libc::signal(libc::SIGTERM, handler);
        }
    }

    pub fn set(path: Option<&Path>) {
        let new = path
            .and_then(|p| CString::new(p.as_os_str().as_bytes()).ok())
            .map_or(std::ptr::null_mut(), CString::into_raw);
        let old = TEMP.swap(new, Ordering::SeqCst);
        if !old.is_null() {
            // SAFETY: `old` came from CString::into_raw and is no longer
            // reachable through TEMP.
            drop(unsafe { CString::from_raw(old) });
        }
    }
}

#[cfg(not(unix))]
mod imp {
    use std::path::Path;
    pub fn install() {}
    pub fn set(_: Option<&Path>) {}
}

pub use imp::install;

/// While alive, an interrupt removes `path`.
pub struct Cleanup;

impl Cleanup {
    pub fn new(path: &Path) -> Cleanup {
        imp::set(Some(path));
        Cleanup
    }
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        imp::set(None);
    }
}
