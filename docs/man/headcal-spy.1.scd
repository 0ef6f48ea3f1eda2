headcal-spy(1)

# NAME

headcal-spy - watch headcal's LCM traffic with lcm-spy

# SYNOPSIS

*headcal-spy* [_LCM-SPY OPTIONS_]

*headcal-spy* *--headless*

# DESCRIPTION

*headcal-spy* starts Debian's *lcm-spy* with headcal's message types
(_headcal-lcmtypes.jar_) on its class path, so every headcal channel is decoded field by
field. It also sets *JAVA_TOOL_OPTIONS=-XX:+IgnoreUnrecognizedVMOptions*: the lcm-spy of LCM
1.3.1 passes a JVM option that Java 17 no longer knows.

Options are passed to *lcm-spy*, for example *--lcm-url=udpm://239.255.76.67:7667?ttl=0*.

# OPTIONS

*--headless*
	Open no window: print how many LCM types the jar holds and their names, then exit
	(0 when it found any).

# ENVIRONMENT

*HEADCAL_LCMTYPES_JAR*
	The jar to use. Otherwise: the build tree (*$HEADCAL_BUILD/lcmtypes/* or _build/_ beside
	the script), then _/usr/share/java/headcal-lcmtypes.jar_.

*LCM_DEFAULT_URL*
	The LCM network lcm-spy listens to.

# SEE ALSO

*headcald*(8), *headcal*(1)
