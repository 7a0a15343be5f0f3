//! Flush-to-zero on the simulation thread: the decaying far field of the implicit solution
//! underflows into subnormals, which are slow on x86-64; a guard sets FTZ/DAZ and restores the
//! previous mode on drop (as rapier's FTZ guard).

/// Flushes subnormal numbers to zero on this thread (x86-64 MXCSR FTZ | DAZ) while the
/// returned guard lives; dropping it restores the previous mode. The decaying far field of the
/// implicit solution underflows into subnormals, which made the same loop 2–4× slower on this
/// project's machines; values below 1e-308 carry no physics here. Elsewhere than x86-64 it does
/// nothing.
pub fn flush_denormals() -> FlushDenormals {
    FlushDenormals::new()
}

/// Flush-to-zero mode of this thread, restored on drop (see [`flush_denormals`]). Not `Send`:
/// MXCSR is per thread, so the guard must be dropped on the thread that made it.
#[must_use = "the previous floating-point mode is restored when the guard is dropped"]
pub struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    previous: u32,
    _not_send: std::marker::PhantomData<*const ()>,
}

/// FTZ (bit 15) and DAZ (bit 6) of MXCSR.
#[cfg(target_arch = "x86_64")]
const FTZ_DAZ: u32 = 0x8040;

impl FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    fn new() -> Self {
        let mut previous: u32 = 0;
        // SAFETY: stmxcsr only stores the 32-bit MXCSR register of this thread to the given,
        // valid and aligned u32; ldmxcsr loads a value that differs from the current one only in
        // the FTZ and DAZ bits, which every x86-64 CPU supports (SSE2 is part of the baseline),
        // so no reserved bit is set and no exception is raised. Rust code does not rely on the
        // denormal mode for soundness.
        unsafe {
            std::arch::asm!("stmxcsr [{}]", in(reg) &mut previous, options(nostack));
            let csr = previous | FTZ_DAZ;
            std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack));
        }
        FlushDenormals {
            previous,
            _not_send: std::marker::PhantomData,
        }
    }

    #[cfg(not(target_arch = "x86_64"))]
    fn new() -> Self {
        FlushDenormals {
            _not_send: std::marker::PhantomData,
        }
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the MXCSR value read from this thread when the guard was made (the
        // guard is not Send, so this is the same thread): a value the CPU accepted before.
        unsafe {
            std::arch::asm!("ldmxcsr [{}]", in(reg) &self.previous, options(nostack));
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod ftz_tests {
    #[test]
    fn flush_denormals_makes_subnormal_results_zero_until_dropped() {
        std::thread::spawn(|| {
            let tiny = std::hint::black_box(f64::MIN_POSITIVE);
            assert!(tiny / 4.0 > 0.0, "subnormals exist before the flush");
            {
                let _guard = super::flush_denormals();
                let tiny = std::hint::black_box(f64::MIN_POSITIVE);
                assert_eq!(tiny / 4.0, 0.0);
            }
            let tiny = std::hint::black_box(f64::MIN_POSITIVE);
            assert!(
                tiny / 4.0 > 0.0,
                "the guard restored the previous mode on drop"
            );
        })
        .join()
        .unwrap();
    }
}
