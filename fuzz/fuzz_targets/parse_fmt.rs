//! Fuzz target: any bytes → parse and fmt must not panic, the fast path
//! must agree with the pest grammar, and formatting must be idempotent.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let parsed = hpdc::syntax::parse(src);
    if let Some(fast) = hpdc::syntax::parse_fast(src) {
        let pest = hpdc::syntax::parse_with_pest(src);
        assert!(pest.errors.is_empty());
        assert_eq!(fast, pest.file);
    }
    if let Ok(out) = hpdc::format::format_source(src) {
        assert_eq!(
            hpdc::format::format_source(&out).as_deref(),
            Ok(out.as_str())
        );
    }
    let _ = hpdc::format::print(&parsed.file);
});
