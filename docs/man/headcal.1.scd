headcal(1)

# NAME

headcal - plan, run and inspect measuring-head calibrations

# SYNOPSIS

*headcal* _COMMAND_ [_OPTIONS_]

*headcal* *--help* | *--version*

# DESCRIPTION

*headcal* is the command-line front end of *headcald*(8). It plans calibration stations from a
configuration, sends commands to the daemon over LCM, follows its progress, and shows stored
results. *headcal --help* lists the commands this build has; *headcal* _COMMAND_ *--help*
describes each.

# COMMANDS

*start* [*--axes* _x,y_] [*--repeats* _N_] [*--mode* _hold_|_reapproach_]
	Start a calibration of the given axes (default: the configured ones), with _N_ pairs of
	readings per axis. In _hold_ mode only the end link turns between the two readings; in
	_reapproach_ mode the arm moves away and back.

*abort*
	Abort the running calibration: the daemon retracts the probe, stops motion requests and
	returns to idle.

*confirm*
	In manual motion mode, confirm that the robot has been jogged to the published target.
	The daemon checks the encoders before it reads.

*status*
	Print the daemon's cycle state once.

*watch*
	Follow the cycle live, with a progress bar.

*results*
	List the stored calibrations.

*show* [_ID_|*latest*]
	Show one stored calibration.

*sim* *--config* _FILE_
	Run a simulated cell (encoders on CAN, sensors on Modbus TCP, a controller on LCM).

*demo*
	Run a whole calibration against a simulated cell and print the result beside the truth.

# EXIT STATUS

*0*
	Success.

*1*
	A runtime failure.

*2*
	A usage or configuration error.

*3*
	The job cannot be done, for example an axis with no reachable station.

# ENVIRONMENT

*LCM_DEFAULT_URL*
	The LCM network to use when the configuration names none.

# SEE ALSO

*headcald*(8), *headcald.conf*(5), *headcal-spy*(1)
