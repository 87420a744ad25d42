//! Exchange lists: the inputs each slave receives and the outputs it gives, flattened.

#[derive(Debug, Clone, Copy)]
pub(crate) enum RealSource {
    /// While building: slot `slot` of `slave`'s Real read list.
    Output {
        slave: usize,
        slot: usize,
    },
    /// At run time: index into `Exchange::rout`.
    Global(usize),
    Line(usize),
    Signal(usize),
}

#[derive(Debug, Default)]
pub(crate) struct SlaveIo {
    pub(crate) real_in_vrs: Vec<u32>,
    pub(crate) real_in: Vec<f64>,
    pub(crate) real_src: Vec<RealSource>,
    pub(crate) int_in_vrs: Vec<u32>,
    pub(crate) int_in: Vec<i32>,
    pub(crate) int_src: Vec<(usize, usize)>,
    pub(crate) bool_in_vrs: Vec<u32>,
    pub(crate) bool_in: Vec<bool>,
    pub(crate) bool_src: Vec<(usize, usize)>,
    pub(crate) real_out_vrs: Vec<u32>,
    pub(crate) real_out: Vec<f64>,
    pub(crate) int_out_vrs: Vec<u32>,
    pub(crate) int_out: Vec<i32>,
    pub(crate) bool_out_vrs: Vec<u32>,
    pub(crate) bool_out: Vec<bool>,
    pub(crate) str_out_vrs: Vec<u32>,
    pub(crate) str_out: Vec<String>,
    /// `(real_out slot, line)`: push these outputs into delay lines after each step.
    pub(crate) feeds: Vec<(usize, usize)>,
}

/// The runtime form of every slave's exchange lists, flattened into contiguous arrays
/// (slave `i` owns `at[i]..at[i + 1]` of each), so a macro step chases few pointers.
/// Sources and probes hold global indices into these arrays.
#[derive(Debug, Default)]
pub(crate) struct Exchange {
    pub(crate) rin_at: Vec<usize>,
    pub(crate) rin_vrs: Vec<u32>,
    pub(crate) rin: Vec<f64>,
    pub(crate) rsrc: Vec<RealSource>,
    /// The same sources split by kind, so the common case is a plain copy loop:
    /// `(rin index, rout index)`, `(rin index, line)`, `(rin index, signal)`.
    pub(crate) direct_at: Vec<usize>,
    pub(crate) direct: Vec<(usize, usize)>,
    pub(crate) lined_at: Vec<usize>,
    pub(crate) lined: Vec<(usize, usize)>,
    pub(crate) signaled_at: Vec<usize>,
    pub(crate) signaled: Vec<(usize, usize)>,
    pub(crate) iin_at: Vec<usize>,
    pub(crate) iin_vrs: Vec<u32>,
    pub(crate) iin: Vec<i32>,
    pub(crate) isrc: Vec<usize>,
    pub(crate) bin_at: Vec<usize>,
    pub(crate) bin_vrs: Vec<u32>,
    pub(crate) bin: Vec<bool>,
    pub(crate) bsrc: Vec<usize>,
    pub(crate) rout_at: Vec<usize>,
    pub(crate) rout_vrs: Vec<u32>,
    pub(crate) rout: Vec<f64>,
    pub(crate) iout_at: Vec<usize>,
    pub(crate) iout_vrs: Vec<u32>,
    pub(crate) iout: Vec<i32>,
    pub(crate) bout_at: Vec<usize>,
    pub(crate) bout_vrs: Vec<u32>,
    pub(crate) bout: Vec<bool>,
    /// Strings stay per slave (rare, and they allocate anyway).
    pub(crate) sout_vrs: Vec<Vec<u32>>,
    pub(crate) sout: Vec<Vec<String>>,
    pub(crate) feeds_at: Vec<usize>,
    /// `(global rout index, line)`.
    pub(crate) feeds: Vec<(usize, usize)>,
}

impl Exchange {
    pub(crate) fn flatten(io: Vec<SlaveIo>) -> Self {
        let mut x = Exchange::default();
        let starts = |len: &dyn Fn(&SlaveIo) -> usize| {
            let mut at = vec![0];
            for o in &io {
                at.push(at.last().unwrap() + len(o));
            }
            at
        };
        x.rin_at = starts(&|o| o.real_in.len());
        x.iin_at = starts(&|o| o.int_in.len());
        x.bin_at = starts(&|o| o.bool_in.len());
        x.rout_at = starts(&|o| o.real_out.len());
        x.iout_at = starts(&|o| o.int_out.len());
        x.bout_at = starts(&|o| o.bool_out.len());
        x.feeds_at = starts(&|o| o.feeds.len());
        for (i, o) in io.iter().enumerate() {
            x.rin_vrs.extend(&o.real_in_vrs);
            x.rin.extend(&o.real_in);
            x.rsrc.extend(o.real_src.iter().map(|s| match *s {
                RealSource::Output { slave, slot } => RealSource::Global(x.rout_at[slave] + slot),
                other => other,
            }));
            x.iin_vrs.extend(&o.int_in_vrs);
            x.iin.extend(&o.int_in);
            x.isrc
                .extend(o.int_src.iter().map(|&(sl, k)| x.iout_at[sl] + k));
            x.bin_vrs.extend(&o.bool_in_vrs);
            x.bin.extend(&o.bool_in);
            x.bsrc
                .extend(o.bool_src.iter().map(|&(sl, k)| x.bout_at[sl] + k));
            x.rout_vrs.extend(&o.real_out_vrs);
            x.rout.extend(&o.real_out);
            x.iout_vrs.extend(&o.int_out_vrs);
            x.iout.extend(&o.int_out);
            x.bout_vrs.extend(&o.bool_out_vrs);
            x.bout.extend(&o.bool_out);
            x.sout_vrs.push(o.str_out_vrs.clone());
            x.sout.push(o.str_out.clone());
            x.feeds
                .extend(o.feeds.iter().map(|&(slot, l)| (x.rout_at[i] + slot, l)));
        }
        x.direct_at.push(0);
        x.lined_at.push(0);
        x.signaled_at.push(0);
        for i in 0..io.len() {
            for n in x.rin_at[i]..x.rin_at[i + 1] {
                match x.rsrc[n] {
                    RealSource::Global(g) => x.direct.push((n, g)),
                    RealSource::Line(l) => x.lined.push((n, l)),
                    RealSource::Signal(g) => x.signaled.push((n, g)),
                    RealSource::Output { .. } => unreachable!("converted above"),
                }
            }
            x.direct_at.push(x.direct.len());
            x.lined_at.push(x.lined.len());
            x.signaled_at.push(x.signaled.len());
        }
        x
    }
}
