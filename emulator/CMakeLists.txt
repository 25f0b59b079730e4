# evtraj::pixel_model (no GL) and evtraj::render (OSMesa + analytic renderer): see the emulator issue.
