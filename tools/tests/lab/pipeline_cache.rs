//! `DEFERLIGHT_PIPELINE_CACHE`: the Vulkan pipeline cache is written to the
//! file when the context ends and read back by the next run, validation clean.
use deferlight_test_support as common;

use std::process::Command;

#[test]
fn the_pipeline_cache_file_is_written_and_read_back() {
    if common::with_gpu("pipeline cache: device probe", |_| ()).is_none() {
        return;
    }
    let root = &common::repo_root();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("pipeline_cache");
    std::fs::create_dir_all(&dir).unwrap();
    let cache = dir.join("pipelines.bin");
    let _ = std::fs::remove_file(&cache);
    let run = || {
        let out = Command::new(env!("CARGO_BIN_EXE_deferlight"))
            .args(["render", "assets/tests/spot.json", "--validation", "-o"])
            .arg(dir.join("spot.png"))
            .env(deferlight::vk::ENV_PIPELINE_CACHE, &cache)
            .env("DEFERLIGHT_SHADER_CACHE", common::shader_cache_dir())
            .current_dir(root)
            .output()
            .expect("run deferlight");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "{text}");
    };
    run();
    let first = std::fs::metadata(&cache)
        .expect("the cache file was written")
        .len();
    assert!(first > 0, "the cache file is empty");
    run();
    assert!(std::fs::metadata(&cache).unwrap().len() >= first);
}
