//! The flow check on made-up techniques: order, two writers, missing writers, circles.
use super::*;
use Slot::*;
use Stage::*;
use Use::*;

fn t(name: &'static str, uses: &[(Stage, Slot, Use)]) -> (&'static str, Vec<SlotUse>) {
    (name, uses.iter().map(|&(s, slot, how)| SlotUse::new(s, slot, how)).collect())
}

#[test]
fn a_reader_registered_before_its_writer_is_ordered_after_it() {
    let ts = [t("fog", &[(AfterScene, Hdr, Modify)]), t("ice", &[(AfterScene, Hdr, Modify)]), t("forward", &[(SceneColour, Hdr, Write)]), t("tone", &[(Post, Hdr, Read), (Post, Display, Write)])];
    let o = order(&ts).unwrap();
    assert_eq!(o.len(), super::super::STAGES.len());
    assert_eq!(o[2], vec![0, 1, 2, 3], "no constraints at SceneColour: registration order");
    assert_eq!(o[3], vec![0, 1, 2, 3], "modifiers of a slot written at an earlier stage keep registration order");
    let ts = [t("particles", &[(LightViews, Cards, ReadIfAny), (LightViews, MinMax, Write)]), t("hair", &[(LightViews, Cards, Write)])];
    assert_eq!(order(&ts).unwrap()[1], vec![1, 0], "the writer of a slot read at the same stage comes first");
}

#[test]
fn a_slot_written_twice_names_both_writers() {
    let ts = [t("particles", &[(LightViews, MinMax, Write)]), t("hair", &[(LightViews, MinMax, Write)])];
    assert_eq!(order(&ts), Err(FlowError::TwoWriters { slot: MinMax, first: "particles", second: "hair" }));
    assert_eq!(order(&ts).unwrap_err().to_string(), "the MinMax slot is written by both particles and hair; one technique makes a slot");
}

#[test]
fn a_required_slot_without_a_writer_is_one_error_naming_the_reader() {
    let ts = [t("ice", &[(AfterScene, Hdr, Modify)])];
    let e = order(&ts).unwrap_err();
    assert_eq!(e, FlowError::NoWriter { slot: Hdr, reader: "ice", stage: AfterScene, later: None });
    assert_eq!(e.to_string(), "ice needs the Hdr slot at AfterScene, which no technique of this scene writes");
    let ts = [t("prt", &[(LightViews, Sky, Read)]), t("sky", &[(SceneColour, Sky, Write)])];
    assert_eq!(order(&ts).unwrap_err(), FlowError::NoWriter { slot: Sky, reader: "prt", stage: LightViews, later: Some("sky") });
    let ts = [t("prt", &[(LightViews, Sky, ReadIfAny)])];
    assert!(order(&ts).is_ok(), "an optional read does without");
}

#[test]
fn techniques_that_need_each_other_at_one_stage_are_a_circle() {
    let ts = [t("a", &[(LightViews, Sh, Write), (LightViews, Sky, Read)]), t("b", &[(LightViews, Sky, Write), (LightViews, Sh, Read)]), t("c", &[])];
    assert_eq!(order(&ts), Err(FlowError::Cycle { stage: LightViews, techniques: vec!["a", "b"] }));
}

#[test]
fn a_change_to_a_slot_the_technique_did_not_declare_is_found() {
    let declared = [SlotUse::new(AfterScene, Hdr, Modify), SlotUse::new(LightViews, MinMax, Write)];
    let before = [(MinMax, None), (Hdr, Some(vec![(4, 1)]))];
    let modified = [(MinMax, None), (Hdr, Some(vec![(4, 2)]))];
    assert_eq!(undeclared_change(&declared, AfterScene, &before, &modified), None, "a declared modify");
    assert_eq!(undeclared_change(&declared, LightViews, &before, &modified), Some(Hdr), "declared at another stage only");
    let written = [(MinMax, Some(vec![(9, 1)])), (Hdr, Some(vec![(4, 1)]))];
    assert_eq!(undeclared_change(&declared, LightViews, &before, &written), None);
    assert_eq!(undeclared_change(&declared[..1], LightViews, &before, &written), Some(MinMax));
    assert_eq!(undeclared_change(&[], Post, &before, &before), None, "nothing changed");
}
