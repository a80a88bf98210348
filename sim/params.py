"""``plugins.rig.with`` parameters of the pybullet rig (the rig and its plugin factory share them)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class PybulletRigParams(BaseModel):
    """``plugins.rig.with`` parameters of the pybullet rig."""

    model_config = ConfigDict(extra="forbid")

    camera_width: int = Field(320, ge=16, le=1920)  # px
    camera_height: int = Field(240, ge=16, le=1080)  # px
    camera_pitch_deg: float = Field(30.0, ge=0.0, le=90.0)  # deg below the trunk's x axis
    physics_hz: float = Field(240.0, ge=100.0, le=2000.0)  # Hz
    control_decimation: int = Field(2, ge=1, le=10)  # physics steps per gait/arm update
    solver_iterations: int = Field(25, ge=5, le=500)
    leg_kp: float = Field(0.3, gt=0.0, le=2.0)  # pybullet positionGain of the leg motors
    depth_noise: bool = True  # D435 depth noise on the camera
    camera_hz: float = Field(5.0, gt=0.0, le=60.0)  # Hz, the camera's own frame rate
    #: s from exposure to delivery; 0: frame() renders the present, synchronously
    camera_latency: float = Field(0.1, ge=0.0, le=2.0)
    #: forked processes rendering the camera's captures in turn beside the physics (0: in
    #: the rig's own process, as with the GUI or where fork is unavailable)
    camera_processes: int = Field(1, ge=0, le=8)
    force_noise_std: float = Field(0.0, ge=0.0, le=50.0)  # N, noise on raw tip samples
    press_factor: float = Field(1.1, ge=1.0, le=2.0)  # press force limit / f_hard
    hold_time: float = Field(1.0, gt=0.0, le=10.0)  # s, hold before "hold complete"
    gui: bool = False
