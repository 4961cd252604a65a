#![no_main]
// The body is odocab_fuzz::candump (crates/fuzz), which ./test replays on the corpus.
libfuzzer_sys::fuzz_target!(|data: &[u8]| odocab_fuzz::candump(data));
