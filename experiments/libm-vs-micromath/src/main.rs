//! libm vs micromath for the policy's transcendental functions: speed on this host and the
//! effect on a sampled 2-way head (the Pen policy's heads are 2-way softmaxes).
use micromath::F32Ext;
use std::hint::black_box;
use std::time::Instant;

fn p_libm(d: f32) -> f32 { 1.0 / (1.0 + libm::expf(-d)) }
fn p_mm(d: f32) -> f32 { 1.0 / (1.0 + F32Ext::exp(-d)) }

fn main() {
    // xorshift for inputs
    let mut s = 0x9e3779b97f4a7c15u64;
    let mut next = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s >> 40) as f32 / (1u64 << 24) as f32 };
    let n = 1_000_000;
    let xs: Vec<f32> = (0..n).map(|_| next() * 20.0 - 10.0).collect();
    let us: Vec<f32> = (0..n).map(|_| next()).collect();
    // accuracy of exp
    let mut max_rel = 0f64; let mut mean_rel = 0f64;
    for &x in &xs { let a = libm::exp(x as f64); let m = F32Ext::exp(x) as f64; let r = ((m - a) / a).abs(); mean_rel += r; if r > max_rel { max_rel = r; } }
    let ml: Vec<f32> = xs.iter().map(|&x| libm::expf(x)).collect();
    let mut libm_rel = 0f64; for (i,&x) in xs.iter().enumerate(){ let a = libm::exp(x as f64); libm_rel = libm_rel.max(((ml[i] as f64 - a)/a).abs()); }
    println!("exp relative error on [-10,10]: micromath mean {:.2e} max {:.2e}; libm expf max {:.2e}", mean_rel / n as f64, max_rel, libm_rel);
    // effect on sampled actions of a 2-way head: action = (u < p)
    let mut differ = 0; let mut mean_dp = 0f64;
    for i in 0..n { let a = us[i] < p_libm(xs[i]); let b = us[i] < p_mm(xs[i]); if a != b { differ += 1; } mean_dp += (p_libm(xs[i]) - p_mm(xs[i])).abs() as f64; }
    println!("2-way head, logit difference uniform in [-10,10]: sampled action differs in {} of {} draws ({:.3} %), mean |dp| {:.2e}", differ, n, 100.0 * differ as f64 / n as f64, mean_dp / n as f64);
    // greedy: argmax never changes since sign of d decides it
    for round in 0..3 {
        let t = Instant::now(); let mut acc = 0f32; for &x in &xs { acc += libm::expf(black_box(x)); } black_box(acc); let tl = t.elapsed().as_secs_f64();
        let t = Instant::now(); let mut acc = 0f32; for &x in &xs { acc += F32Ext::exp(black_box(x)); } black_box(acc); let tm = t.elapsed().as_secs_f64();
        println!("round {round}: expf libm {:.2} ns, micromath {:.2} ns per call (ratio libm/micromath {:.2})", tl / n as f64 * 1e9, tm / n as f64 * 1e9, tl / tm);
    }
}
