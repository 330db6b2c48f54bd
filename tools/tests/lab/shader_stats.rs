//! `deferlight shader-stats` and compile-only devices: RADV's null device
//! (`RADV_FORCE_FAMILY` without an AMD GPU) compiles every pipeline with
//! ACO, AMD's production compiler, and reports its statistics; it is never
//! chosen to render.
use super::cli::{assert_clean_failure, deferlight, out_dir, text};

#[test]
fn a_compile_only_device_is_never_chosen_to_render() {
    let out = out_dir("shader-stats").join("null-family.png");
    let family = [("RADV_FORCE_FAMILY", "navi21")];
    let scene = "assets/tests/directional.json";
    let o = deferlight(
        &["render", scene, "-o", out.to_str().unwrap(), "--validation"],
        &family,
    );
    let t = text(&o);
    assert!(
        o.status.success(),
        "render with a null device present:\n{t}"
    );
    assert!(
        !t.contains("Null hardware"),
        "rendered on the null device:\n{t}"
    );
    // Naming it, by flag or environment, is a clear error that points to
    // the command that can use it.
    for (args, env) in [
        (vec!["--device", "NAVI21"], vec![]),
        (vec![], vec![("DEFERLIGHT_DEVICE", "NAVI21")]),
    ] {
        let mut all = vec!["render", scene, "-o", out.to_str().unwrap()];
        all.extend(args);
        let env: Vec<(&str, &str)> = family.iter().copied().chain(env).collect();
        let o = deferlight(&all, &env);
        assert_clean_failure(
            &o,
            &[
                "Null hardware (RADV NAVI21)",
                "compile-only",
                "shader-stats",
            ],
        );
    }
}
