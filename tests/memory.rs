//! Memory stays flat over many instantiate/free cycles and library load/unload cycles.
//! One test in its own binary, so no other test allocates meanwhile.

mod common;

use common::*;
use coupler_draft_gear::choices::SystemKind;
use coupler_draft_gear::fmi2::types::{Fmi2Status, Fmi2String};
use coupler_draft_gear::variables::{Integer, Real};
use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::CString;
use std::sync::atomic::{AtomicIsize, Ordering};

/// Counts the bytes alive on the heap.
struct Counting;
static LIVE: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn rss_kib() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: usize = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4
}

fn cycle() {
    let fmu = Fmu::initialized("cycle", |f| {
        f.set_integer(Integer::ASystem, SystemKind::QKX100_13A.code());
        f.set_integer(Integer::BSystem, SystemKind::QKX100_13A.code());
    });
    for k in 0..3 {
        fmu.set_reals(&[Real::BX, Real::BVx], &[-17.3 + 0.01 * k as f64, 0.01]);
        assert_eq!(fmu.do_step(k as f64 * 1e-3, 1e-3), Fmi2Status::Ok);
    }
}

#[test]
fn memory_is_flat_over_instance_and_library_cycles() {
    for _ in 0..200 {
        cycle();
    }
    let (live0, rss0) = (LIVE.load(Ordering::SeqCst), rss_kib());
    for _ in 0..2000 {
        cycle();
    }
    let (live1, rss1) = (LIVE.load(Ordering::SeqCst), rss_kib());
    eprintln!("2000 instantiate/free cycles: live heap {live0} -> {live1} bytes, RSS {rss0} -> {rss1} KiB");
    assert_eq!(live1, live0, "heap bytes leaked over 2000 cycles");
    assert!(rss1 <= rss0 + 256, "RSS grew from {rss0} KiB to {rss1} KiB");

    // `cargo test` builds the library with all its crate types, the cdylib beside this test
    // binary in target/<profile>/deps, whatever the profile and target directory.
    let exe = std::env::current_exe().unwrap();
    let so = exe.parent().unwrap().join(format!(
        "{}coupler_draft_gear{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(so.exists(), "{} missing: `cargo test` should have built the cdylib", so.display());
    let path = CString::new(so.to_str().unwrap()).unwrap();
    let load_unload = || unsafe {
        let lib = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        assert!(!lib.is_null());
        let sym = libc::dlsym(lib, c"fmi2GetVersion".as_ptr());
        assert!(!sym.is_null());
        let version: extern "C" fn() -> Fmi2String = std::mem::transmute(sym);
        assert_eq!(std::ffi::CStr::from_ptr(version()).to_str().unwrap(), "2.0");
        assert_eq!(libc::dlclose(lib), 0);
    };
    for _ in 0..20 {
        load_unload();
    }
    let rss0 = rss_kib();
    for _ in 0..200 {
        load_unload();
    }
    let rss1 = rss_kib();
    eprintln!("200 dlopen/dlclose cycles of the cdylib: RSS {rss0} -> {rss1} KiB");
    assert!(rss1 <= rss0 + 512, "RSS grew from {rss0} KiB to {rss1} KiB");
}
