/* A second DDS: Cyclone DDS (Debian's cyclonedds-dev, types generated from idl/ by Cyclone's idlc)
 * joins a Vantage domain over UDP on loopback and takes range images, map deltas and service
 * statuses. For each sample it prints one JSON line with a digest of every field, computed as
 * digest.hpp defines it for the Fast DDS side (tests/cyclone/README.md), so a test compares what
 * arrived with what was sent, field for field.
 *
 *   vantage_cyclone_reader --domain N [--range-images A] [--map-deltas B] [--statuses C] [--timeout-s T]
 *
 * Exits 0 once A, B and C samples arrived; 1 when the time runs out first (naming what is missing);
 * 2 on bad usage or a DDS error. Prints "ready" once its readers exist. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "map.h"
#include "sensor.h"
#include "status.h"

/* Loopback only, unicast discovery: nothing leaves the host. Peers at 127.0.0.1 are asked at the
 * ports of participant indices 0..MaxAutoParticipantIndex, where Fast DDS listens too. */
static const char kConfig[] =
    "<CycloneDDS><Domain id=\"any\">"
    "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
    "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "<Internal><SocketReceiveBufferSize min=\"4MB\"/></Internal>"
    "</Domain></CycloneDDS>";

/* FNV-1a 64 over the fields in IDL order: integers and enums little endian at their size, floats
 * by their IEEE bits, strings and sequences as a uint32 length then the elements. */
typedef struct {
  uint64_t h;
} digest_t;
static void d_bytes(digest_t* d, const void* p, size_t n) {
  const unsigned char* b = (const unsigned char*)p;
  for (size_t i = 0; i < n; i++) {
    d->h ^= b[i];
    d->h *= 1099511628211ULL;
  }
}
static void d_u32(digest_t* d, uint32_t v) { d_bytes(d, &v, 4); } /* little-endian host (x86-64, arm64) */
static void d_u64(digest_t* d, uint64_t v) { d_bytes(d, &v, 8); }
static void d_f32(digest_t* d, float v) { d_bytes(d, &v, 4); }
static void d_f64(digest_t* d, double v) { d_bytes(d, &v, 8); }
static void d_str(digest_t* d, const char* s) {
  const size_t n = strlen(s);
  d_u32(d, (uint32_t)n);
  d_bytes(d, s, n);
}
static void d_header(digest_t* d, const vantage_msg_Header* h) {
  d_str(d, h->run_id);
  d_u64(d, h->scan_sequence);
  d_u64(d, h->stamp_ns);
  d_str(d, h->frame_id);
}
static void d_vec(digest_t* d, const vantage_msg_Vector3* v) {
  d_f64(d, v->x);
  d_f64(d, v->y);
  d_f64(d, v->z);
}
static void d_pose(digest_t* d, const vantage_msg_Pose* p) {
  d_vec(d, &p->position);
  d_f64(d, p->orientation.x);
  d_f64(d, p->orientation.y);
  d_f64(d, p->orientation.z);
  d_f64(d, p->orientation.w);
}

static uint64_t digest_range_image(const vantage_msg_RangeImage* m) {
  digest_t d = {14695981039346656037ULL};
  d_header(&d, &m->header);
  d_u64(&d, m->request_id);
  d_u32(&d, m->width);
  d_u32(&d, m->height);
  d_u32(&d, (uint32_t)m->angular_model);
  d_f64(&d, m->fov_rad);
  d_f64(&d, m->min_range_m);
  d_f64(&d, m->max_range_m);
  d_u32(&d, m->ranges_m._length);
  for (uint32_t i = 0; i < m->ranges_m._length; i++) d_f32(&d, m->ranges_m._buffer[i]);
  d_pose(&d, &m->T_world_sensor);
  for (int i = 0; i < 6; i++) d_f64(&d, m->joints_rad[i]);
  return d.h;
}

static uint64_t digest_map_delta(const vantage_msg_MapDelta* m) {
  digest_t d = {14695981039346656037ULL};
  d_header(&d, &m->header);
  d_u64(&d, m->base_version);
  d_u64(&d, m->new_version);
  d_vec(&d, &m->grid.origin_m);
  d_f64(&d, m->grid.voxel_m);
  for (int i = 0; i < 3; i++) d_u32(&d, m->grid.dims[i]);
  d_u32(&d, (uint32_t)m->encoding);
  d_u32(&d, m->change_count);
  d_u32(&d, m->payload._length);
  d_bytes(&d, m->payload._buffer, m->payload._length);
  return d.h;
}

static uint64_t digest_status(const vantage_msg_ServiceStatus* m) {
  digest_t d = {14695981039346656037ULL};
  d_header(&d, &m->header);
  d_str(&d, m->service);
  d_u32(&d, (uint32_t)m->state);
  d_str(&d, m->detail);
  d_u64(&d, m->last_sequence);
  d_u64(&d, m->map_version);
  d_u64(&d, m->model_version);
  d_u64(&d, m->processed_count);
  d_u64(&d, m->rejected_count);
  d_u32(&d, m->unmatched_inputs);
  d_u32(&d, m->outputs._length);
  for (uint32_t i = 0; i < m->outputs._length; i++) {
    d_str(&d, m->outputs._buffer[i].topic);
    d_u32(&d, m->outputs._buffer[i].matched_readers);
  }
  d_u32(&d, m->stages._length);
  for (uint32_t i = 0; i < m->stages._length; i++) {
    const vantage_msg_StageTiming* s = &m->stages._buffer[i];
    d_str(&d, s->stage);
    d_f64(&d, s->last_s);
    d_f64(&d, s->mean_s);
    d_f64(&d, s->max_s);
    d_u64(&d, s->count);
  }
  return d.h;
}

typedef struct {
  const char* topic;
  const dds_topic_descriptor_t* desc;
  int durable; /* TRANSIENT_LOCAL: a late reader still gets the writer's history */
  long wanted;
  long got;
  dds_entity_t reader;
} input_t;

static int fail_dds(const char* what, dds_return_t rc) {
  fprintf(stderr, "vantage_cyclone_reader: %s: %s\n", what, dds_strretcode(rc));
  return 2;
}

int main(int argc, char** argv) {
  long domain = -1, timeout_s = 30;
  input_t inputs[3] = {
      {"vantage/sensor/range_image", &vantage_msg_RangeImage_desc, 0, 0, 0, 0},
      {"vantage/map/delta", &vantage_msg_MapDelta_desc, 1, 0, 0, 0},
      {"vantage/status", &vantage_msg_ServiceStatus_desc, 1, 0, 0, 0},
  };
  for (int i = 1; i + 1 < argc; i += 2) {
    const long v = strtol(argv[i + 1], NULL, 10);
    if (strcmp(argv[i], "--domain") == 0) domain = v;
    else if (strcmp(argv[i], "--range-images") == 0) inputs[0].wanted = v;
    else if (strcmp(argv[i], "--map-deltas") == 0) inputs[1].wanted = v;
    else if (strcmp(argv[i], "--statuses") == 0) inputs[2].wanted = v;
    else if (strcmp(argv[i], "--timeout-s") == 0) timeout_s = v;
    else {
      fprintf(stderr, "vantage_cyclone_reader: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (domain < 0 || domain > 232 || argc % 2 == 0) {
    fprintf(stderr, "usage: vantage_cyclone_reader --domain N [--range-images A] [--map-deltas B] [--statuses C] [--timeout-s T]\n");
    return 2;
  }
  /* VANTAGE_CYCLONE_CONFIG replaces the built-in configuration (e.g. to add <Tracing>). */
  const char* config = getenv("VANTAGE_CYCLONE_CONFIG") ? getenv("VANTAGE_CYCLONE_CONFIG") : kConfig;
  const dds_entity_t dom = dds_create_domain((dds_domainid_t)domain, config);
  if (dom < 0) return fail_dds("dds_create_domain", dom);
  const dds_entity_t participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (participant < 0) return fail_dds("dds_create_participant", participant);
  for (int i = 0; i < 3; i++) {
    dds_qos_t* qos = dds_create_qos();
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(2));
    dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_durability(qos, inputs[i].durable ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    const dds_entity_t topic = dds_create_topic(participant, inputs[i].desc, inputs[i].topic, NULL, NULL);
    if (topic < 0) return fail_dds(inputs[i].topic, topic);
    inputs[i].reader = dds_create_reader(participant, topic, qos, NULL);
    dds_delete_qos(qos);
    if (inputs[i].reader < 0) return fail_dds(inputs[i].topic, inputs[i].reader);
  }
  printf("ready\n");
  fflush(stdout);

  const dds_time_t deadline = dds_time() + DDS_SECS(timeout_s);
  for (;;) {
    int done = 1;
    for (int i = 0; i < 3; i++) {
      void* samples[8] = {NULL};
      dds_sample_info_t infos[8];
      const dds_return_t n = dds_take(inputs[i].reader, samples, infos, 8, 8);
      if (n < 0) return fail_dds("dds_take", n);
      for (int k = 0; k < n; k++) {
        if (!infos[k].valid_data) continue;
        uint64_t digest = 0, seq = 0;
        const char* extra = "";
        char text[128] = "";
        if (i == 0) {
          const vantage_msg_RangeImage* m = samples[k];
          digest = digest_range_image(m);
          seq = m->header.scan_sequence;
          snprintf(text, sizeof text, ", \"values\": %" PRIu32, m->ranges_m._length);
        } else if (i == 1) {
          const vantage_msg_MapDelta* m = samples[k];
          digest = digest_map_delta(m);
          seq = m->new_version;
          snprintf(text, sizeof text, ", \"payload_bytes\": %" PRIu32, m->payload._length);
        } else {
          const vantage_msg_ServiceStatus* m = samples[k];
          digest = digest_status(m);
          seq = m->header.scan_sequence;
          snprintf(text, sizeof text, ", \"service\": \"%s\", \"stages\": %" PRIu32, m->service, m->stages._length);
        }
        extra = text;
        printf("{\"topic\": \"%s\", \"sequence\": %" PRIu64 ", \"digest\": \"%016" PRIx64 "\"%s}\n", inputs[i].topic, seq,
               digest, extra);
        inputs[i].got++;
      }
      if (n > 0) dds_return_loan(inputs[i].reader, samples, n);
      if (inputs[i].got < inputs[i].wanted) done = 0;
    }
    fflush(stdout);
    if (done) break;
    if (dds_time() > deadline) {
      for (int i = 0; i < 3; i++) {
        if (inputs[i].got < inputs[i].wanted)
          fprintf(stderr, "vantage_cyclone_reader: %s: %ld of %ld samples after %ld s\n", inputs[i].topic, inputs[i].got,
                  inputs[i].wanted, timeout_s);
      }
      dds_delete(participant);
      return 1;
    }
    dds_sleepfor(DDS_MSECS(5));
  }
  dds_delete(participant);
  dds_delete(dom);
  return 0;
}
