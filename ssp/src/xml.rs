//! Writing XML with quick-xml: elements with attributes, children through a closure.

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

pub struct Xml {
    w: Writer<Vec<u8>>,
}

impl Xml {
    pub fn new() -> Self {
        let mut x = Xml {
            w: Writer::new_with_indent(Vec::new(), b' ', 2),
        };
        x.put(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
        x
    }

    // Writing into a Vec cannot fail.
    fn put(&mut self, e: Event) {
        self.w.write_event(e).expect("writing XML to memory");
    }

    /// `<name attrs.../>`.
    pub fn empty(&mut self, name: &str, attrs: &[(&str, &str)]) {
        self.put(Event::Empty(
            BytesStart::new(name).with_attributes(attrs.iter().copied()),
        ));
    }

    /// `<name attrs...>children</name>`.
    pub fn elem(&mut self, name: &str, attrs: &[(&str, &str)], children: impl FnOnce(&mut Self)) {
        self.put(Event::Start(
            BytesStart::new(name).with_attributes(attrs.iter().copied()),
        ));
        children(self);
        self.put(Event::End(BytesEnd::new(name)));
    }

    /// An element holding only text (escaped).
    pub fn text_elem(&mut self, name: &str, attrs: &[(&str, &str)], text: &str) {
        self.put(Event::Start(
            BytesStart::new(name).with_attributes(attrs.iter().copied()),
        ));
        // Only <, > and & need escaping in text (readable JSON inside).
        self.put(Event::Text(BytesText::from_escaped(
            quick_xml::escape::partial_escape(text),
        )));
        self.put(Event::End(BytesEnd::new(name)));
    }

    pub fn finish(self) -> String {
        let mut s = String::from_utf8(self.w.into_inner()).expect("quick-xml writes UTF-8");
        s.push('\n');
        s
    }
}
