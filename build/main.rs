//! Generates, from modelDescription/variables.toml (the one source of the interface):
//! - `$OUT_DIR/variables.rs`: the FMI-version-neutral variable table (names, value
//!   references, causality, start values, ranges) every skin dispatches on;
//! - `$OUT_DIR/bindings.rs`: what each variable binds to in the coupler model (its dispatch);
//! - `$OUT_DIR/modelDescription.xml`: the FMI 2.0 model description, embedded in the
//!   library and written into the .fmu by the packaging tool.
//!
//! - `$OUT_DIR/choices.rs` and `$OUT_DIR/choices.h`: the choices as Rust enums and C codes.
//!
//! One module per product: `source` parses and expands the file, `fmi2_xml` and
//! `rust_tables` generate from the expanded variables, and `fmi3` the FMI 3.0 description
//! and terminals (`$OUT_DIR/fmi3/`, `$OUT_DIR/fmi3.rs`). The GUID is a hash of the FMI 2.0 description, so any change to the interface
//! changes it.

mod choices;
mod fmi2_xml;
mod fmi3;
mod rust_tables;
mod source;

use std::path::PathBuf;

fn main() {
    let path = "modelDescription/variables.toml";
    println!("cargo:rerun-if-changed={path}");
    println!("cargo:rerun-if-changed=build");
    let text = std::fs::read_to_string(path).expect("read modelDescription/variables.toml");
    let mut src: source::Source = toml::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    source::cite_manual(&mut src);
    let vars = source::expand(&src);
    source::validate(&src, &vars);
    let placeholder = "{00000000-0000-0000-0000-000000000000}";
    let guid = source::guid_of(&fmi2_xml::model_description(&src, &vars, placeholder));
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out.join("modelDescription.xml"), fmi2_xml::model_description(&src, &vars, &guid)).unwrap();
    std::fs::write(out.join("variables.rs"), rust_tables::variables(&src, &vars, &guid)).unwrap();
    std::fs::write(out.join("bindings.rs"), rust_tables::bindings(&vars)).unwrap();
    std::fs::write(out.join("choices.rs"), choices::rust(&src, &vars)).unwrap();
    std::fs::write(out.join("choices.h"), choices::c_header(&src)).unwrap();
    fmi3::generate(&src, &vars, &out);
}
