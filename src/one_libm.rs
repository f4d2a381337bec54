//! One math library on every platform. The C math functions that the compiled code calls
//! (`f64::sin` lowers to a call of `sin`, `powf` to `pow`, ...) are defined here from the `libm`
//! crate (a Rust port of musl's), so linux64, win64 and aarch64 compute the same bits. Left to
//! each platform's own (glibc; msvcrt and mingw-w64's libmingwex), they differ in the last bits,
//! and a trajectory grows that (stick-slip switching) to 1e-7 between linux64 and win64.
//! The definitions bind inside this library only: ELF marks them hidden (below), the Windows
//! export list is cut to the FMI functions (scripts/mingw-link), zig's version script lists only
//! those; tests compare the exports with FMI2_EXPORTS.
macro_rules! unary {
    ($($name:ident),*) => {$(
        #[no_mangle]
        pub extern "C" fn $name(x: f64) -> f64 {
            libm::$name(x)
        }
        #[cfg(target_os = "linux")]
        core::arch::global_asm!(concat!(".hidden ", stringify!($name)));
    )*};
}

macro_rules! binary {
    ($($name:ident = $f:ident),*) => {$(
        #[no_mangle]
        pub extern "C" fn $name(x: f64, y: f64) -> f64 {
            libm::$f(x, y)
        }
        #[cfg(target_os = "linux")]
        core::arch::global_asm!(concat!(".hidden ", stringify!($name)));
    )*};
}

unary!(
    sin, cos, tan, asin, acos, atan, sinh, cosh, tanh, asinh, acosh, atanh, exp, exp2, expm1, log,
    log2, log10, log1p, cbrt
);
binary!(pow = pow, atan2 = atan2, hypot = hypot);
// msvcrt's name of hypot, which Rust's std calls on Windows.
#[cfg(windows)]
binary!(_hypot = hypot);

/// GNU's sin and cos at once, which LLVM calls for `sin_cos` on Linux and MinGW.
///
/// # Safety
/// `sin` and `cos` must be valid for writes.
#[cfg(any(target_os = "linux", windows))]
#[no_mangle]
pub unsafe extern "C" fn sincos(x: f64, sin: *mut f64, cos: *mut f64) {
    let (s, c) = libm::sincos(x);
    // SAFETY: LLVM passes two valid f64 slots (the only caller).
    unsafe {
        *sin = s;
        *cos = c;
    }
}
#[cfg(target_os = "linux")]
core::arch::global_asm!(".hidden sincos");
