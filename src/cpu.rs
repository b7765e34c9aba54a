//! Which instruction set the SIMD kernels run on: detected once, capped by the `NULLSPACE_ISA`
//! environment variable, then fixed for the process.
//!
//! `NULLSPACE_ISA=portable` forces the portable kernels end to end (what CI and the tests use to
//! check them on a processor that has more); `avx2` caps x86-64 at AVX2; `avx512` or `native`
//! (or unset) takes the best the processor has. A value naming more than the processor has gives
//! the best it has; an unknown value is ignored with a warning. Every instruction set gives the
//! same bits (the kernels are one body, see `lane`), so the choice changes speed only.

use std::sync::OnceLock;

/// An instruction set the kernels are compiled for, in increasing order of width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Isa {
    /// No target features beyond the baseline (SSE2 on x86-64, NEON on aarch64).
    Portable,
    /// AVX2 with FMA: four-lane registers, two to a kernel lane group.
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX-512F and DQ with FMA: eight-lane registers.
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// Every instruction set this processor runs, portable first.
    pub(crate) fn supported() -> Vec<Isa> {
        let mut out = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx2() {
                out.push(Isa::Avx2);
            }
            if has_avx512() {
                out.push(Isa::Avx512);
            }
        }
        out
    }

    /// Its name as `NULLSPACE_ISA` spells it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => "avx512",
        }
    }
}

/// The instruction set of this process's kernels (see the module's docs).
#[inline]
pub(crate) fn isa() -> Isa {
    static CHOSEN: OnceLock<Isa> = OnceLock::new();
    *CHOSEN.get_or_init(|| choose(std::env::var("NULLSPACE_ISA").ok().as_deref()))
}

/// The best supported instruction set not above the one `setting` names (`None`: the best).
fn choose(setting: Option<&str>) -> Isa {
    let best = *Isa::supported()
        .last()
        .expect("portable is always supported");
    let cap = match setting.map(str::trim) {
        None | Some("" | "native" | "auto") => return best,
        Some(name) => match Isa::supported().into_iter().find(|i| i.name() == name) {
            Some(isa) => isa,
            None if ["avx2", "avx512"].contains(&name) => best,
            None => {
                tracing::warn!("NULLSPACE_ISA={name:?} is not portable, avx2 or avx512: ignored");
                best
            }
        },
    };
    cap.min(best)
}

/// AVX-512F and DQ with FMA: the eight-lane kernels.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("fma")
}

/// AVX2 with FMA: the four-lane kernels.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_setting_caps_the_instruction_set() {
        let best = *Isa::supported().last().unwrap();
        assert_eq!(choose(None), best);
        assert_eq!(choose(Some("native")), best);
        assert_eq!(choose(Some("portable")), Isa::Portable);
        assert_eq!(choose(Some(" portable ")), Isa::Portable);
        assert_eq!(choose(Some("nonsense")), best);
        assert!(choose(Some("avx2")) <= best);
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            assert_eq!(choose(Some("avx2")), Isa::Avx2);
        }
    }
}
