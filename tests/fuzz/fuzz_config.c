/* libFuzzer: the whole config path from memory, as headcald --check-config runs it
 * (hc_config_parse: the INI layer, then every module's tables and cross-checks, then the
 * unknown-key check). Properties: a refused config names the file ("f.conf:..."); an
 * accepted one prints (hc_config_print) without trouble. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <headcal/hc_config.h>

static struct hc_config cfg; /* large: keep it off the stack */
static FILE *sink;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct hc_error err = {0};
	int rc;

	if (!sink)
		sink = fopen("/dev/null", "w");
	rc = hc_config_parse("f.conf", (const char *)data, size, &cfg, &err);
	if (rc < 0) {
		if (rc != err.code || strncmp(err.msg, "f.conf", 6) != 0) {
			fprintf(stderr, "rc %d, error without its file: code %d '%s'\n", rc,
				err.code, err.msg);
			abort();
		}
		return 0;
	}
	if (rc != 0)
		abort();
	hc_config_print(sink, &cfg);
	return 0;
}
