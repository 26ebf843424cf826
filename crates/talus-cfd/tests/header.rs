//! `include/talus_cfd.h` is generated from `src/ffi.rs` (its constants, its `extern "C"`
//! functions and their doc comments): this test generates it again and fails when the
//! committed header differs. `TALUS_CFD_BLESS=1 cargo test -p talus-cfd --test header`
//! rewrites it.

use std::path::Path;

/// The C type of a Rust parameter or return type of the interface.
fn c_type(rust: &str) -> String {
    let t = rust.trim();
    let base = |b: &str| -> String {
        match b {
            "f64" => "double".into(),
            "i32" => "int32_t".into(),
            "u32" => "uint32_t".into(),
            "i64" => "int64_t".into(),
            "u64" => "uint64_t".into(),
            "usize" => "size_t".into(),
            "c_char" => "char".into(),
            "TalusCfd" => "TalusCfd".into(),
            other => panic!("no C type for `{other}`: extend c_type"),
        }
    };
    if let Some(rest) = t.strip_prefix("*const ") {
        format!("const {} *", base(rest.trim()))
    } else if let Some(rest) = t.strip_prefix("*mut ") {
        format!("{} *", base(rest.trim()))
    } else {
        format!("{} ", base(t))
    }
}

fn generate(src: &str) -> String {
    let mut out = String::from(
        "/* talus_cfd.h: the C interface of Talus's coupled CFD-DEM run.\n \
         * Generated from crates/talus-cfd/src/ffi.rs by its `header` test; do not edit.\n \
         * Licence: MIT OR Apache-2.0. */\n\
         #ifndef TALUS_CFD_H\n#define TALUS_CFD_H\n\n#include <stddef.h>\n#include <stdint.h>\n\n\
         #ifdef __cplusplus\nextern \"C\" {\n#endif\n\n\
         /* A coupled run (opaque). */\ntypedef struct TalusCfd TalusCfd;\n\n",
    );
    let lines: Vec<&str> = src.lines().collect();
    let mut doc: Vec<String> = Vec::new();
    let mut k = 0;
    while k < lines.len() {
        let l = lines[k].trim();
        if let Some(d) = l.strip_prefix("///") {
            doc.push(d.trim().to_string());
            k += 1;
            continue;
        }
        if l.starts_with("#[") {
            k += 1;
            continue;
        }
        // the `# Safety` part stays in the Rust docs
        let text: Vec<&String> = doc.iter().take_while(|d| !d.starts_with("# Safety")).collect();
        let comment = if text.is_empty() {
            String::new()
        } else {
            let body: Vec<String> = text.iter().map(|d| d.replace('`', "")).collect();
            format!("/* {} */\n", body.join("\n   ").trim_end())
        };
        if let Some(rest) = l.strip_prefix("pub const TALUS_CFD_") {
            let (name, value) = rest.split_once(':').unwrap();
            let value = value.split_once('=').unwrap().1.trim().trim_end_matches(';');
            out.push_str(&format!("{comment}#define TALUS_CFD_{name} {value}\n\n"));
        } else if l.starts_with("pub extern \"C\" fn") || l.starts_with("pub unsafe extern \"C\" fn") {
            // the signature up to the body's brace
            let mut sig = String::new();
            while !sig.contains('{') {
                sig.push_str(lines[k].trim());
                sig.push(' ');
                k += 1;
            }
            let sig = sig.split('{').next().unwrap();
            let name = sig.split("fn ").nth(1).unwrap().split('(').next().unwrap().trim();
            let args = &sig[sig.find('(').unwrap() + 1..sig.rfind(')').unwrap()];
            let ret = sig.rsplit_once("->").map_or("void ".to_string(), |(_, r)| c_type(r));
            let params: Vec<String> = args
                .split(',')
                .map(str::trim)
                .filter(|a| !a.is_empty())
                .map(|a| {
                    let (n, t) = a.split_once(':').unwrap();
                    format!("{}{}", c_type(t), n.trim())
                })
                .collect();
            let params = if params.is_empty() {
                "void".to_string()
            } else {
                params.join(", ")
            };
            out.push_str(&format!("{comment}{ret}{name}({params});\n\n"));
            doc.clear();
            continue;
        }
        doc.clear();
        k += 1;
    }
    out.push_str("#ifdef __cplusplus\n}\n#endif\n\n#endif /* TALUS_CFD_H */\n");
    out
}

#[test]
fn the_committed_header_is_the_one_generated_from_the_rust_functions() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::fs::read_to_string(root.join("src/ffi.rs")).unwrap();
    let want = generate(&src);
    let path = root.join("include/talus_cfd.h");
    if std::env::var_os("TALUS_CFD_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "include/talus_cfd.h is not the header of src/ffi.rs: run TALUS_CFD_BLESS=1 cargo test -p talus-cfd --test header"
    );
    // every function of the interface is in it
    for f in [
        "talus_cfd_create",
        "talus_cfd_set_mesh",
        "talus_cfd_advance",
        "talus_cfd_checksum",
    ] {
        assert!(want.contains(&format!("{f}(")), "{f}");
    }
}
