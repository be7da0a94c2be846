//! Embeds every stored fixture (`fixtures/<env>/*.fix`) into the conformance tests, so the
//! test binaries carry their data and run unchanged under qemu, Node's WASI or natively.

use std::fmt::Write as _;
use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut list = String::from("&[\n");
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .map(|d| d.flatten().collect())
        .unwrap_or_default();
    dirs.sort_by_key(|e| e.path());
    for dir in dirs {
        if !dir.path().is_dir() {
            continue;
        }
        println!("cargo:rerun-if-changed={}", dir.path().display());
        let mut files: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .collect();
        files.sort();
        for f in files {
            if f.extension().is_some_and(|x| x == "fix") {
                println!("cargo:rerun-if-changed={}", f.display());
                let stem = f.file_stem().unwrap().to_string_lossy().into_owned();
                let abs = f.canonicalize().unwrap();
                writeln!(
                    list,
                    "    ({stem:?}, include_bytes!({:?})),",
                    abs.display().to_string()
                )
                .unwrap();
            }
        }
    }
    list.push(']');
    let out = Path::new(&std::env::var("OUT_DIR").unwrap()).join("fixtures.rs");
    std::fs::write(out, list).unwrap();
}
