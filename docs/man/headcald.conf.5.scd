headcald.conf(5)

# NAME

headcald.conf - configuration of the headcal calibration daemon

# SYNOPSIS

_/etc/headcal/headcald.conf_

# DESCRIPTION

One INI file configures *headcald*(8) and *headcal*(1). Sections are written *[name]* or, for a
section that exists once per object, *[kind name]* (for example *[joint q2]*). Keys are
*key = value*; a comment starts with *;* or *#* at the start of a line, or with *;* after a
value.
Key names carry their unit (*\_m*, *\_deg*). Unknown sections and keys are errors, and every
error names the file and the line. *headcald --check-config* validates a file and prints the
effective configuration, defaults included.

# [robot]

*name* = _NAME_
	The robot's name: letters, digits, _\__ or _-_. It names the LCM channels
	(HEADCAL\_<NAME>\_STATUS and so on, in upper case). Required.

*kinematics* = *scara* | *dh*
	The kinematic model. Required.

*l2\_m*, *l3\_m* = _LENGTH_
	SCARA only: the lengths of link 2 (shoulder to elbow) and link 3 (elbow to the end-link
	axis), in metres. Required for *scara*.

# [joint NAME]

One section per joint. SCARA joints are *q1* (prismatic, z), *q2*, *q3* (the arm) and *q4* (the
end link); with *dh* kinematics every joint is described.

*min\_deg*, *max\_deg* (revolute), *min\_m*, *max\_m* (prismatic)
	The joint limits, inclusive. An angle is admissible when angle + k\*360 lies inside.

*error\_deg* (revolute), *error\_m* (prismatic)
	The joint error: a bound for the *patent* and *worst* metrics, one standard deviation for
	*rms*.

*type* = *revolute* | *prismatic*
	*dh* only. Required.

*a\_m*, *alpha\_deg*, *d\_m*, *theta\_deg*
	*dh* only: the Denavit-Hartenberg parameters of the joint.

# [tool]

*x\_m*, *y\_m*, *z\_m*
	The nominal head offset in the end-link frame, in metres (default 0). The calibration
	measures the true *x* and *y*.

# [planner]

*metric* = *patent* | *worst* | *rms*
	How the error along the measured axis is computed from the joint errors (default
	*patent*).

*singularity\_margin\_deg* = _ANGLE_
	Keep |sin q3| >= sin(_ANGLE_): away from the stretched and folded poses (default 5).

*reach\_margin\_m* = _DISTANCE_
	Distance kept from full reach and from the inner hole of the workspace (default 0).

*height\_m* = _HEIGHT_
	Height of the measuring plane (*dh*), or q1 at the stations (*scara*) (default 0).

*starts* = _N_
	Multistart count of the numerical planner (default 24).

*seed* = _N_
	Seed of the numerical planner's starts (default 1).

# EXAMPLE

The worked example of the method, a SCARA with 300 mm and 200 mm links:

```
[robot]
name = scara1
kinematics = scara
l2_m = 0.30
l3_m = 0.20

[joint q2]
min_deg = -140
max_deg = 140
error_deg = 0.01

[joint q3]
min_deg = -150
max_deg = 150
error_deg = 0.01

[planner]
metric = patent
singularity_margin_deg = 5
```

More examples are in _/usr/share/headcal/examples/_.

# SEE ALSO

*headcald*(8), *headcal*(1)
