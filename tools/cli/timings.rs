//! `deferlight render --timings`: where one run's wall time went, as an
//! aligned table of phases with milliseconds and their share of the total.
use std::time::Instant;

use deferlight::renderer::{PassTimings, SetupTimings};

/// The phases of one run, in order, timed as they happen.
pub struct Phases {
    start: Instant,
    rows: Vec<Row>,
    notes: Vec<String>,
}

#[derive(Clone)]
struct Row {
    name: String,
    ms: f64,
    note: String,
}

impl Phases {
    /// Starts the clock of the whole run.
    pub fn start() -> Self {
        Phases {
            start: Instant::now(),
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Adds a row of `ms` milliseconds.
    pub fn add(&mut self, name: &str, ms: f64, note: impl Into<String>) {
        self.rows.push(Row {
            name: name.into(),
            ms,
            note: note.into(),
        });
    }

    /// Runs `work` and adds its wall time as a row.
    pub fn time<T>(&mut self, name: &str, work: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = work();
        self.add(name, ms_since(t), "");
        out
    }

    /// A line printed under the table.
    pub fn note(&mut self, text: impl Into<String>) {
        self.notes.push(text.into());
    }

    /// The renderer's construction, split as [`SetupTimings`] measured it.
    pub fn add_setup(&mut self, s: &SetupTimings) {
        let shaders = s.shaders_compiled + s.shaders_from_disk + s.shaders_from_memory;
        self.add(
            "shader compile (shaderc)",
            s.shader_compile_ms,
            format!(
                "{shaders} shaders: {} compiled, {} from the disk cache, {} from memory",
                s.shaders_compiled, s.shaders_from_disk, s.shaders_from_memory
            ),
        );
        self.add(
            "pipeline creation (Vulkan)",
            s.pipeline_creation_ms,
            "shader modules and pipelines",
        );
        self.add(
            "upload (geometry, textures)",
            s.upload_ms,
            "staging, copies, waits",
        );
        let other = s.total_ms - s.shader_compile_ms - s.pipeline_creation_ms - s.upload_ms;
        self.add(
            "renderer setup, other",
            other.max(0.0),
            "targets, layouts, descriptor sets",
        );
    }

    /// The frames: the first one's passes apart (on lavapipe they include
    /// the driver's shader compilation at the first dispatch), the later
    /// ones together, and the read-back of the last.
    pub fn add_frames(&mut self, frames: &[PassTimings]) {
        let Some(first) = frames.first() else {
            return;
        };
        let last = frames.last().unwrap_or(first);
        let readback =
            last.readback_copy_ms.unwrap_or(0.0) + last.readback_convert_ms.unwrap_or(0.0);
        let passes = |t: &PassTimings| {
            t.gbuffer_ms.unwrap_or(0.0) + t.cull_ms.unwrap_or(0.0) + t.shade_ms.unwrap_or(0.0)
        };
        let first_note = "GPU timestamps; includes the driver's JIT at first dispatch";
        let mut pass = |name: &str, ms: Option<f64>, note: &str| match ms {
            Some(ms) => self.add(&format!("frame 1: {name}"), ms, note),
            None => self.note(format!("frame 1: {name}: no timestamps on this device")),
        };
        pass("gbuffer pass", first.gbuffer_ms, first_note);
        if first.cull_ms.is_some() {
            pass("cull pass", first.cull_ms, first_note);
        }
        pass("shade pass", first.shade_ms, first_note);
        let first_readback = if frames.len() == 1 { readback } else { 0.0 };
        self.add(
            "frame 1: record, submit, wait",
            (first.frame_ms - passes(first) - first_readback).max(0.0),
            "frame wall time less its passes and read-back",
        );
        if frames.len() > 1 {
            let later: f64 = frames[1..].iter().map(|t| t.frame_ms).sum::<f64>() - readback;
            self.add(
                &format!("frames 2..{}", frames.len()),
                later.max(0.0),
                "wall time, read-back apart",
            );
            let ms = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3} ms"));
            let mut warm = format!(
                "frame {} (warm) passes: gbuffer {}",
                frames.len(),
                ms(last.gbuffer_ms)
            );
            if last.cull_ms.is_some() {
                warm.push_str(&format!(", cull {}", ms(last.cull_ms)));
            }
            warm.push_str(&format!(", shade {}", ms(last.shade_ms)));
            self.note(warm);
        } else {
            self.note(
                "frame 1's pass times include the driver's shader compilation at the first \
                 dispatch (lavapipe JIT-compiles there); --frames 2 or more shows a warm frame",
            );
        }
        self.add(
            "read-back: copy (GPU)",
            last.readback_copy_ms.unwrap_or(0.0),
            "images to the host-visible buffer",
        );
        self.add(
            "read-back: convert (host)",
            last.readback_convert_ms.unwrap_or(0.0),
            "map, bytes to RGBA float",
        );
    }

    /// The rows as JSON: `phases` (name, ms, note) with the `other` row,
    /// `total_ms` and the `notes`.
    pub fn json(&self) -> serde_json::Value {
        let (rows, total) = self.rows_and_total();
        let phases: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| serde_json::json!({"phase": r.name, "ms": r.ms, "note": r.note}))
            .collect();
        serde_json::json!({"phases": phases, "total_ms": total, "notes": self.notes})
    }

    /// The rows, then an `other` row for the time no row accounts for, and
    /// the total wall time since [`Phases::start`].
    fn rows_and_total(&self) -> (Vec<Row>, f64) {
        let total = ms_since(self.start);
        let accounted: f64 = self.rows.iter().map(|r| r.ms).sum();
        let mut rows = self.rows.clone();
        rows.push(Row {
            name: "other".into(),
            ms: (total - accounted).max(0.0),
            note: "argument parsing, printing, trace and image checks, rounding".into(),
        });
        (rows, total)
    }

    /// The table, with an `other` row for the time no row accounts for and
    /// the total wall time since [`Phases::start`].
    pub fn table(&self) -> String {
        let (rows, total) = self.rows_and_total();
        let total_row = Row {
            name: "total".into(),
            ms: total,
            note: "wall clock of the whole command".into(),
        };
        let width = rows
            .iter()
            .chain([&total_row])
            .map(|r| r.name.len())
            .max()
            .unwrap_or(0)
            .max("phase".len());
        let pct = |ms: f64| if total > 0.0 { 100.0 * ms / total } else { 0.0 };
        let mut out = String::from("timings (wall clock unless marked GPU; % of the total):\n");
        out.push_str(&format!(
            "  {:<width$}  {:>10}  {:>6}\n",
            "phase", "ms", "%"
        ));
        let line = |r: &Row| {
            let note = if r.note.is_empty() {
                String::new()
            } else {
                format!("  {}", r.note)
            };
            format!(
                "  {:<width$}  {:>10.3}  {:>5.1}%{note}\n",
                r.name,
                r.ms,
                pct(r.ms)
            )
        };
        for r in &rows {
            out.push_str(&line(r));
        }
        out.push_str(&line(&total_row));
        for n in &self.notes {
            out.push_str(&format!("  note: {n}\n"));
        }
        out
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
