//! The Verilog `visage rtl` writes with its defaults (node set 1, Horner, the default
//! word widths, the default face's two-point rig) is committed under `rtl/`, so a
//! change to the hardware shows in review. `UPDATE_RTL=1 cargo test` rewrites it.

use std::path::PathBuf;

use visage_render::datapath::Config;
use visage_render::interval::{Eval, NodeSet};
use visage_rtl::design;
use visage_rtl::silicon::WorkloadKind;

#[test]
fn the_committed_verilog_is_what_the_model_writes() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../rtl");
    let config = Config::default();
    let phong = WorkloadKind::phong_unit(&WorkloadKind::Face.scene(), &config);
    let modules = design(&config, NodeSet::Set1, Eval::Horner, &phong);
    assert_eq!(modules.len(), 7);
    let update = std::env::var_os("UPDATE_RTL").is_some();
    let mut stale = Vec::new();
    for m in &modules {
        let path = dir.join(format!("{}.v", m.name));
        if update {
            std::fs::create_dir_all(&dir).expect("create rtl/");
            std::fs::write(&path, &m.text).expect("write the Verilog");
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(m.text.as_str()) {
            stale.push(path.display().to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "the model writes different Verilog than {stale:?}: review the change and run UPDATE_RTL=1 cargo test -p visage-rtl --test rtl_copies"
    );
}
