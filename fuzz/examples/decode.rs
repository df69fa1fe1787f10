use arbitrary::{Arbitrary, Unstructured};
fn main() {
    let bytes = std::fs::read(std::env::args().nth(1).unwrap()).unwrap();
    let tiny = radiosity_fuzz::TinyScene::arbitrary_take_rest(Unstructured::new(&bytes)).unwrap();
    println!("{}", tiny.to_json());
    eprintln!("shots {}", 1 + usize::from(tiny.shots % 8));
}
