//! Every WGSL file in shaders/ parses and validates with naga (no device needed).

#[test]
fn every_shader_parses_and_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "wgsl") {
            continue;
        }
        let mut src = std::fs::read_to_string(&p).unwrap();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("grow_") {
            // The grow stages are compiled with the shared snippets prepended; the snippets
            // themselves are checked as part of them.
            match pointpath::gpu::grow::source(&name) {
                Some(s) => src = s,
                None => continue,
            }
        }
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", p.display(), e.emit_to_string(&src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {e:?}", p.display()));
        assert!(
            src.starts_with("// pointpath."),
            "{}: header comment missing",
            p.display()
        );
        n += 1;
    }
    assert!(n >= 3, "found {n} shaders");
}
