//! Scene lighting derived from assets: sun extraction from HDR skies. (In progress.)
