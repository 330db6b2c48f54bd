//! `NoContraction` on every floating-point arithmetic instruction of a SPIR-V
//! module. Without it, Vulkan lets a driver fuse, reassociate and distribute
//! the arithmetic ("Evaluation of Expressions"), so no error bound could be
//! stated for the shader as written; with it, each operation is evaluated as
//! written, within its own precision, which is what the precision model
//! (`deferlight_verify::precision`) evaluates. GLSL's `precise` does the same only for
//! the expressions that feed a `precise` variable within one function, so the
//! decorations are added to the compiled module instead. That module must
//! not have been through SPIRV-Tools' optimizer, which fuses `a * b + c`
//! into `Fma` on its own (`super::optimization`).

/// SPIR-V's NoContraction decoration.
const NO_CONTRACTION: u32 = 42;
const OP_DECORATE: u32 = 71;

/// Floating-point arithmetic opcodes (they produce float results by
/// definition): OpFNegate, OpFAdd, OpFSub, OpFMul, OpFDiv, OpFRem, OpFMod,
/// OpVectorTimesScalar, OpMatrixTimesScalar, OpVectorTimesMatrix,
/// OpMatrixTimesVector, OpMatrixTimesMatrix, OpOuterProduct, OpDot.
pub const FLOAT_ARITHMETIC: [u32; 14] = [
    127, 129, 131, 133, 136, 140, 141, 142, 143, 144, 145, 146, 147, 148,
];

/// Opcodes of the annotation section (decorations).
const ANNOTATIONS: [u32; 8] = [71, 72, 73, 74, 75, 332, 5632, 5633];

/// One instruction: opcode and its words (the first word included).
pub fn instructions(words: &[u32]) -> impl Iterator<Item = (usize, u32, &[u32])> {
    let mut at = 5.min(words.len());
    std::iter::from_fn(move || {
        let first = *words.get(at)?;
        let count = (first >> 16) as usize;
        if count == 0 || at + count > words.len() {
            return None;
        }
        let start = at;
        at += count;
        Some((start, first & 0xFFFF, &words[start..start + count]))
    })
}

/// The result ids of the floating-point arithmetic instructions of `words`,
/// and the ids already decorated NoContraction.
pub fn float_results(words: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut results = Vec::new();
    let mut decorated = Vec::new();
    for (_, op, inst) in instructions(words) {
        if FLOAT_ARITHMETIC.contains(&op) && inst.len() > 2 {
            results.push(inst[2]);
        } else if op == OP_DECORATE && inst.len() == 3 && inst[2] == NO_CONTRACTION {
            decorated.push(inst[1]);
        }
    }
    (results, decorated)
}

/// `words` with NoContraction on every floating-point arithmetic result that
/// lacks it, the decorations placed after the module's last annotation (or,
/// without one, before its first type declaration). A module this cannot
/// parse is returned unchanged.
pub fn decorate(words: Vec<u32>) -> Vec<u32> {
    let (results, decorated) = float_results(&words);
    let missing: Vec<u32> = results
        .into_iter()
        .filter(|id| !decorated.contains(id))
        .collect();
    if missing.is_empty() {
        return words;
    }
    let mut insert_at = None;
    for (start, op, inst) in instructions(&words) {
        if ANNOTATIONS.contains(&op) {
            insert_at = Some(start + inst.len());
        } else if insert_at.is_none() && (19..=39).contains(&op) {
            // The first OpType*: annotations would have come before it.
            insert_at = Some(start);
        }
    }
    let Some(at) = insert_at else { return words };
    let mut out = Vec::with_capacity(words.len() + 3 * missing.len());
    out.extend_from_slice(&words[..at]);
    for id in missing {
        out.extend_from_slice(&[(3 << 16) | OP_DECORATE, id, NO_CONTRACTION]);
    }
    out.extend_from_slice(&words[at..]);
    out
}

/// GLSL.std.450 instructions that stand for several floating-point
/// operations (Length, Distance, Cross, Normalize, FaceForward, Reflect,
/// Refract, FMix, SmoothStep, Fma): a driver may expand them with fused
/// operations, and an extended instruction carries no NoContraction, so the
/// lighting pass writes them out instead.
pub const COMPOUND_GLSL: [(u32, &str); 10] = [
    (66, "Length"),
    (67, "Distance"),
    (68, "Cross"),
    (69, "Normalize"),
    (70, "FaceForward"),
    (71, "Reflect"),
    (72, "Refract"),
    (46, "FMix"),
    (49, "SmoothStep"),
    (50, "Fma"),
];

/// The compound GLSL.std.450 instructions ([`COMPOUND_GLSL`]) `words` uses.
pub fn compound_instructions(words: &[u32]) -> Vec<&'static str> {
    const OP_EXT_INST_IMPORT: u32 = 11;
    const OP_EXT_INST: u32 = 12;
    let glsl: Vec<u32> = instructions(words)
        .filter(|(_, op, inst)| {
            *op == OP_EXT_INST_IMPORT
                && inst.len() > 2
                && inst[2..]
                    .iter()
                    .flat_map(|w| w.to_le_bytes())
                    .take_while(|b| *b != 0)
                    .eq("GLSL.std.450".bytes())
        })
        .map(|(_, _, inst)| inst[1])
        .collect();
    let mut found = Vec::new();
    for (_, op, inst) in instructions(words) {
        if op == OP_EXT_INST && inst.len() > 4 && glsl.contains(&inst[3]) {
            if let Some((_, name)) = COMPOUND_GLSL.iter().find(|(n, _)| *n == inst[4]) {
                if !found.contains(name) {
                    found.push(*name);
                }
            }
        }
    }
    found
}
