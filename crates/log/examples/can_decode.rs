//! Prints every signal odocab decodes from a candump log through a DBC file, one a
//! line: `LINE<TAB>MESSAGE.SIGNAL<TAB>VALUE` (the raw integer for an unscaled signal,
//! else the physical value, in the shortest text that reads back to the same `f64`).
//! The cantools cross-check (scripts/cantools/check.sh) compares it with cantools'.
//!
//!     cargo run -p odocab-log --example can_decode -- FILE.dbc FILE.log

use odocab_log::can::candump::CandumpReader;
use odocab_log::can::dbc::Dbc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dbc, log] = args.as_slice() else {
        eprintln!("usage: can_decode FILE.dbc FILE.log");
        std::process::exit(2);
    };
    let dbc = Dbc::from_file(dbc)?;
    let mut reader = CandumpReader::open(log)?;
    while let Some(frame) = reader.next_frame()? {
        if frame.remote || frame.error {
            continue;
        }
        let Some(mi) = dbc.message_of(frame.id, frame.extended) else {
            continue;
        };
        let message = &dbc.messages()[mi];
        message.decode(frame.data(), |_, s, v| {
            if s.is_integer() {
                println!("{}\t{}.{}\t{}", reader.line(), message.name, s.name, v.raw);
            } else {
                println!(
                    "{}\t{}.{}\t{:?}",
                    reader.line(),
                    message.name,
                    s.name,
                    v.physical
                );
            }
        });
    }
    Ok(())
}
