//! `NoContraction` on every floating-point arithmetic instruction of a SPIR-V
//! module. Without it, Vulkan lets a driver fuse, reassociate and distribute
//! the arithmetic ("Evaluation of Expressions"), so no error bound could be
//! stated for the shader as written; with it, each operation is evaluated as
//! written, within its own precision, which is what the precision model
//! (`renderer::precision`) evaluates. GLSL's `precise` does the same only for
//! the expressions that feed a `precise` variable within one function, so the
//! decorations are added to the compiled module instead (after the
//! optimizer, which does not fuse or reassociate floating-point arithmetic).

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
