//! `glidelab identify`'s job: [`IdentifyFiles`] names the method ([`Method`]) and the data (a
//! segments or summary file, or a campaign and its batch output folder), and
//! [`IdentifyFiles::identify`] runs it.

use std::path::PathBuf;

use super::trajectory::CurrentModel;
use super::{
    identify_campaign, identify_corrected, identify_steady_campaign, load_measurements, parse_fit, Identification,
    IdentifyOptions, PitchSource,
};
use crate::artifact::OutputDir;
use crate::campaign::Campaign;
use crate::error::{Error, Result};
use crate::model::GliderFile;

/// Identification method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// From the steady segments (speed, glide angle, pitch per steady glide).
    #[default]
    Steady,
    /// From whole trajectories: the dynamics fitted to every frame, release transient included.
    Trajectory,
}

impl Method {
    /// Its name as the reports write it: `steady` or `trajectory`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Steady => "steady",
            Method::Trajectory => "trajectory",
        }
    }
}

/// The measurement chain's systematic errors in the trajectory method (`trajectory::chain`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ChainModel {
    /// Fitted with the coefficients, those the log gives the reference for (its depth: the
    /// plane's scale and roll; its pitch: the tracked pitch's offset).
    #[default]
    Fitted,
    /// Held at zero: the calibration and the tracker taken as exact.
    Held,
}

/// What `glidelab identify` identifies from.
#[derive(Debug, Clone, Default)]
pub struct IdentifyFiles {
    /// Steady or trajectory.
    pub method: Method,
    /// segments.csv or summary.csv (the steady method without a campaign: fitted as they are).
    pub segments: Option<PathBuf>,
    /// The campaign folder (the trajectory method; the steady method corrected for the approach).
    pub campaign: Option<PathBuf>,
    /// Its batch output folder (default `reports/<campaign name>`, [`Campaign::output_dir`]).
    pub tracks: Option<PathBuf>,
    /// The coefficients to fit, comma-separated.
    pub fit: String,
    /// The pitch measurements the steady method uses.
    pub pitch: PitchSource,
    /// The current the trajectory method models.
    pub current: CurrentModel,
    /// Whether the trajectory method fits the measurement chain's errors.
    pub chain: ChainModel,
}

impl IdentifyFiles {
    /// Identifies wing set `wing` starting from the glider file `prior`; also returns where the
    /// data came from, in words (the report's source).
    pub fn identify(&self, prior: &GliderFile, wing: &str) -> Result<(Identification, String)> {
        let campaign = |c: &PathBuf| -> Result<(Campaign, OutputDir)> {
            let c = Campaign::load(c)?;
            let out = OutputDir::new(c.output_dir(self.tracks.as_deref()));
            Ok((c, out))
        };
        match self.method {
            Method::Steady => {
                let opts = IdentifyOptions {
                    fit: parse_fit(&self.fit)?,
                    ..Default::default()
                };
                match (&self.campaign, &self.segments) {
                    (Some(dir), _) => {
                        let (c, out) = campaign(dir)?;
                        Ok((
                            identify_steady_campaign(&c, &out, prior, wing, self.pitch, &opts)?,
                            out.segments().display().to_string(),
                        ))
                    }
                    (None, Some(segments)) => {
                        let data = load_measurements(segments, wing, self.pitch)?;
                        Ok((
                            identify_corrected(prior, wing, &data, &[], &opts)?,
                            segments.display().to_string(),
                        ))
                    }
                    (None, None) => Err(Error::parameter(
                        "segments",
                        "the steady method needs segments.csv (`segments`) or a campaign folder (`campaign`)",
                    )),
                }
            }
            Method::Trajectory => {
                let dir = self
                    .campaign
                    .as_ref()
                    .ok_or_else(|| Error::parameter("campaign", "the trajectory method needs the campaign folder"))?;
                let (c, out) = campaign(dir)?;
                Ok((
                    identify_campaign(
                        &c,
                        &out,
                        prior,
                        wing,
                        &self.fit,
                        self.current,
                        self.chain == ChainModel::Fitted,
                    )?,
                    format!("the trajectories in {}", out.path().display()),
                ))
            }
        }
    }
}
