// Decode the C encoder's samples (lcm_encode_samples DIR) with the Java types of the jar that
// lcm-spy uses: each must decode (same fingerprint), carry robot "scara1", and encode back to
// the same bytes. Run as a single-file program: java -cp JAR:lcm.jar DecodeSamples.java DIR T...
import java.io.ByteArrayOutputStream;
import java.io.DataOutputStream;
import java.nio.file.Files;
import java.nio.file.Paths;
import java.util.Arrays;

public class DecodeSamples {
    public static void main(String[] args) throws Exception {
        int failed = 0;
        for (int i = 1; i < args.length; i++) {
            String t = args[i];
            byte[] data = Files.readAllBytes(Paths.get(args[0], t + ".bin"));
            Object msg = Class.forName("headcal." + t).getConstructor(byte[].class).newInstance(data);
            ByteArrayOutputStream bytes = new ByteArrayOutputStream();
            ((lcm.lcm.LCMEncodable) msg).encode(new DataOutputStream(bytes));
            Object robot = msg.getClass().getField("robot").get(msg);
            boolean ok = "scara1".equals(robot) && Arrays.equals(bytes.toByteArray(), data);
            System.out.println((ok ? "ok   " : "FAIL ") + t + ": " + data.length + " bytes");
            if (!ok)
                failed++;
        }
        System.out.println((args.length - 1 - failed) + " passed, " + failed + " failed");
        System.exit(failed == 0 ? 0 : 1);
    }
}
