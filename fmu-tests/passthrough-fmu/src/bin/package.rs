//! Packages target/fmu/Passthrough.fmu from this crate's release cdylib and its hand-written
//! modelDescription.xml:  cargo build --release && cargo run --release --bin package
//! (scripts/bench.sh does both). An optional argument names the output file.

use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;

fn main() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = std::env::current_exe().expect("own path");
    // The cdylib sits next to this binary (same target dir and profile).
    let so = exe.with_file_name("libpassthrough.so");
    assert!(so.exists(), "{} missing: cargo build --release first", so.display());
    let out: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| crate_dir.join("../../target/fmu/Passthrough.fmu"));
    std::fs::create_dir_all(out.parent().expect("a directory")).expect("create target/fmu");
    let xml = std::fs::read(crate_dir.join("modelDescription.xml")).expect("modelDescription.xml");
    let lib = std::fs::read(&so).expect("read the cdylib");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&out).expect("create the .fmu"));
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, data) in [("modelDescription.xml", &xml), ("binaries/linux64/Passthrough.so", &lib)] {
        zip.start_file(name, opts).expect("zip entry");
        zip.write_all(data).expect("zip write");
    }
    zip.finish().expect("finish the zip");
    println!("{}", out.display());
}
