//! Chrome trace-event files of rendered frames: the JSON object format of the
//! Trace Event Format (`{"traceEvents": [...]}`), which chrome://tracing and
//! Perfetto (ui.perfetto.dev) open. Each GPU pass is a complete event (`"ph":
//! "X"`) on a "GPU" track, placed by its timestamps; each frame's wall time
//! (record, submit, wait, read back) is one on a "host" track.
use serde_json::{json, Value};

use crate::renderer::{PassTimings, PASS_NAMES};

const PID: u32 = 1;
const GPU_TID: u32 = 1;
const HOST_TID: u32 = 2;

/// The trace of `frames` (one [`PassTimings`] each, in order), laid end to
/// end: frame k starts where frame k − 1's wall time ended. `label` names the
/// process (e.g. the scene and device).
pub fn chrome_trace(label: &str, frames: &[PassTimings]) -> String {
    let meta = |tid: u32, name: &str| json!({"name": "thread_name", "ph": "M", "pid": PID, "tid": tid, "args": {"name": name}});
    let mut events: Vec<Value> = vec![
        json!({"name": "process_name", "ph": "M", "pid": PID, "tid": GPU_TID, "args": {"name": label}}),
        meta(GPU_TID, "GPU (timestamp queries)"),
        meta(HOST_TID, "host"),
    ];
    let mut origin_us = 0.0;
    for (k, t) in frames.iter().enumerate() {
        events.push(json!({
            "name": format!("frame {k}"),
            "cat": "host",
            "ph": "X",
            "pid": PID,
            "tid": HOST_TID,
            "ts": origin_us,
            "dur": t.frame_ms * 1e3,
            "args": {"ms": t.frame_ms},
        }));
        for (name, span) in PASS_NAMES.iter().zip(t.spans) {
            if let Some((start, end)) = span {
                events.push(json!({
                    "name": name,
                    "cat": "gpu",
                    "ph": "X",
                    "pid": PID,
                    "tid": GPU_TID,
                    "ts": origin_us + start * 1e3,
                    "dur": (end - start) * 1e3,
                    "args": {"ms": end - start, "frame": k},
                }));
            }
        }
        origin_us += t.frame_ms * 1e3;
    }
    let trace = json!({"traceEvents": events, "displayTimeUnit": "ms"});
    serde_json::to_string_pretty(&trace).expect("JSON values serialize")
}
