package com.easyRobots.engine.strategy;

import java.io.BufferedReader;
import java.io.BufferedWriter;
import java.io.ByteArrayOutputStream;
import java.io.FileDescriptor;
import java.io.FileOutputStream;
import java.io.IOException;
import java.io.InputStreamReader;
import java.io.OutputStreamWriter;
import java.io.Writer;
import java.lang.reflect.InvocationTargetException;
import java.nio.charset.StandardCharsets;
import java.util.ArrayList;
import java.util.HashMap;
import java.util.List;
import java.util.Map;

/**
 * Runs one JavaStrategy for EasyRobots, speaking the line protocol of docs/protocols.md
 * ("JavaStrategy line protocol") on stdin and stdout.
 *
 * <p>Usage: {@code java EasyRobotsHost <class> <number of controlled robots> <ids...>}, ids
 * escaped as on the wire (controlled robots first, then referenced entities).
 */
public final class EasyRobotsHost {
    static final int VERSION = 1;
    private static final int MAX_FRAMES = 12;
    private static final byte[] HEX = "0123456789ABCDEF".getBytes(StandardCharsets.US_ASCII);

    private EasyRobotsHost() {}

    public static void main(String[] args) throws IOException {
        // The protocol owns the real stdout; the user's System.out.println goes to stderr.
        Writer out = new BufferedWriter(new OutputStreamWriter(
                new FileOutputStream(FileDescriptor.out), StandardCharsets.UTF_8), 1 << 16);
        System.setOut(System.err);
        BufferedReader in = new BufferedReader(
                new InputStreamReader(System.in, StandardCharsets.UTF_8), 1 << 16);

        List<String> wireIds = new ArrayList<>();
        List<String> ids = new ArrayList<>();
        AbstractStrategy strategy;
        try {
            if (args.length < 2) {
                throw new IllegalArgumentException("usage: EasyRobotsHost <class> <n> <ids...>");
            }
            int controlled = Integer.parseInt(args[1]);
            for (int i = 2; i < args.length; i++) {
                wireIds.add(args[i]);
                ids.add(unescape(args[i]));
            }
            Class<?> c = Class.forName(args[0]);
            if (!AbstractStrategy.class.isAssignableFrom(c)) {
                throw new IllegalArgumentException(c.getName()
                        + " does not extend com.easyRobots.engine.strategy.AbstractStrategy");
            }
            AbstractStrategy.prepare(
                    new ArrayList<>(ids.subList(0, controlled)),
                    new ArrayList<>(ids.subList(controlled, ids.size())));
            strategy = (AbstractStrategy) c.getDeclaredConstructor().newInstance();
        } catch (Throwable t) {
            out.write("E 0 " + escape(describe(t)) + "\n");
            out.flush();
            System.exit(1);
            return;
        }
        out.write("H " + VERSION + "\n");
        out.flush();

        StringBuilder reply = new StringBuilder(256);
        String line;
        while ((line = in.readLine()) != null) {
            reply.setLength(0);
            String seq = "0";
            try {
                Tick tick = Tick.parse(line);
                seq = tick.seq;
                Map<String, double[]> result;
                try {
                    result = strategy.getSpeeds(tick.positions, tick.speeds);
                } catch (Throwable t) {
                    reply.append("E ").append(seq).append(' ').append(escape(describe(t)));
                    result = null;
                }
                if (reply.length() == 0) {
                    speeds(seq, result, reply);
                }
            } catch (IllegalArgumentException e) {
                reply.setLength(0);
                reply.append("E ").append(seq).append(' ')
                        .append(escape("the host cannot read the line: " + e.getMessage()));
            }
            out.write(reply.append('\n').toString());
            out.flush();
        }
        // Stdin closed: the runtime is done with us. Threads the user started must not keep
        // the JVM alive.
        System.exit(0);
    }

    /** The reply to a tick: `S seq n (id vx vy omega)*`, or an `E` line for a bad result. */
    private static void speeds(String seq, Map<String, double[]> result, StringBuilder reply) {
        if (result == null) {
            reply.append("E ").append(seq).append(' ').append(escape("getSpeeds returned null"));
            return;
        }
        reply.append("S ").append(seq).append(' ').append(result.size());
        for (Map.Entry<String, double[]> e : result.entrySet()) {
            double[] v = e.getValue();
            String problem = null;
            if (e.getKey() == null) {
                problem = "getSpeeds returned a speed for the id null";
            } else if (v == null) {
                problem = "getSpeeds returned null as the speed of " + e.getKey();
            } else if (v.length != 3) {
                problem = "getSpeeds returned " + v.length + " numbers as the speed of "
                        + e.getKey() + "; a speed is {vx, vy, omega}";
            }
            if (problem != null) {
                reply.setLength(0);
                reply.append("E ").append(seq).append(' ').append(escape(problem));
                return;
            }
            reply.append(' ').append(escape(e.getKey()));
            for (double x : v) {
                reply.append(' ').append(Double.toString(x));
            }
        }
    }

    /** One parsed `T` line. */
    private static final class Tick {
        String seq;
        final Map<String, double[]> positions = new HashMap<>();
        final Map<String, double[]> speeds = new HashMap<>();

        static Tick parse(String line) {
            String[] t = line.split(" ");
            if (t.length < 3 || !t[0].equals("T")) {
                throw new IllegalArgumentException("not a T line");
            }
            Tick tick = new Tick();
            tick.seq = t[1];
            int n = Integer.parseInt(t[2]);
            if (t.length != 3 + 7 * n) {
                throw new IllegalArgumentException("expected " + n + " entities");
            }
            for (int i = 0; i < n; i++) {
                int k = 3 + 7 * i;
                String id = unescape(t[k]);
                tick.positions.put(id, new double[] {
                    Double.parseDouble(t[k + 1]), Double.parseDouble(t[k + 2]),
                    Double.parseDouble(t[k + 3])});
                tick.speeds.put(id, new double[] {
                    Double.parseDouble(t[k + 4]), Double.parseDouble(t[k + 5]),
                    Double.parseDouble(t[k + 6])});
            }
            return tick;
        }
    }

    /** An exception as a user reads it: its text and the frames of the user's code. */
    static String describe(Throwable t) {
        if (t instanceof InvocationTargetException && t.getCause() != null) {
            t = t.getCause();
        }
        StringBuilder s = new StringBuilder(t.toString());
        int frames = 0;
        for (StackTraceElement f : t.getStackTrace()) {
            String c = f.getClassName();
            if (c.equals(EasyRobotsHost.class.getName()) || c.startsWith("java.lang.reflect.")
                    || c.startsWith("jdk.internal.reflect.")) {
                break;
            }
            if (frames++ == MAX_FRAMES) {
                s.append("\n\t...");
                break;
            }
            s.append("\n\tat ").append(f);
        }
        for (Throwable c = t.getCause(); c != null && c != t; c = c.getCause()) {
            s.append("\ncaused by: ").append(c);
            if (c.getCause() == c) {
                break;
            }
        }
        return s.toString();
    }

    /** Percent-escapes the UTF-8 bytes that would break a token: controls, space, `%`, DEL. */
    static String escape(String s) {
        boolean plain = true;
        for (int i = 0; i < s.length() && plain; i++) {
            char c = s.charAt(i);
            plain = c > 0x20 && c != '%' && c != 0x7f;
        }
        if (plain) {
            return s;
        }
        byte[] in = s.getBytes(StandardCharsets.UTF_8);
        ByteArrayOutputStream out = new ByteArrayOutputStream(in.length + 16);
        for (byte b : in) {
            int u = b & 0xff;
            if (u <= 0x20 || u == '%' || u == 0x7f) {
                out.write('%');
                out.write(HEX[u >> 4]);
                out.write(HEX[u & 15]);
            } else {
                out.write(u);
            }
        }
        return new String(out.toByteArray(), StandardCharsets.UTF_8);
    }

    static String unescape(String s) {
        if (s.indexOf('%') < 0) {
            return s;
        }
        byte[] utf8 = s.getBytes(StandardCharsets.UTF_8);
        byte[] out = new byte[utf8.length];
        int n = 0;
        for (int i = 0; i < utf8.length; i++) {
            if (utf8[i] == '%') {
                if (i + 2 >= utf8.length) {
                    throw new IllegalArgumentException("a % escape is cut short");
                }
                int hi = Character.digit(utf8[i + 1], 16);
                int lo = Character.digit(utf8[i + 2], 16);
                if (hi < 0 || lo < 0) {
                    throw new IllegalArgumentException("a % escape is not two hex digits");
                }
                out[n++] = (byte) (hi * 16 + lo);
                i += 2;
            } else {
                out[n++] = utf8[i];
            }
        }
        return new String(out, 0, n, StandardCharsets.UTF_8);
    }
}
