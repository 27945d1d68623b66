//! The Zenoh middleware under the graph's endpoints: two processes' worth
//! of contexts meet through an in-process router on a loopback port, a
//! sample published on one wakes a [`Waiter`] on the other and arrives
//! intact, and a service request sent without waiting gets its answer;
//! the same holds for the nodes of one process's graph, which share one Zenoh session.
#![cfg(feature = "zenoh")]

use kilobot_msgs as wire;
use kilobot_msgs::topics::Delivery;
use kilobot_ros::graph::GraphOptions;
use kilobot_ros::net::{self, ZenohOptions};
use kilobot_ros::qos;
use kilobot_ros::rmw::{Context, Rmw, Waiter};
use rustdds::mio1::Token;
use std::time::{Duration, Instant};

/// A loopback TCP endpoint no one listens on now.
fn free_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    format!("tcp/127.0.0.1:{port}")
}

/// Waits on `waiter` until `got` returns something, for up to 10 s.
fn wait_for<T>(waiter: &mut Waiter, token: Token, mut got: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(x) = got() {
            return x;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "nothing arrived within 10 s");
        let woken = waiter.wait(Duration::from_millis(200)).unwrap().to_vec();
        assert!(woken.iter().all(|&t| t == token), "woken for {woken:?}, registered {token:?} only");
    }
}

#[test]
fn zenoh_endpoints_meet_through_a_router_and_wake_their_waiter() {
    let endpoint = free_endpoint();
    let _router = net::serve_zenoh_router(&ZenohOptions { connect: endpoint.clone(), serve_router: true }).unwrap();
    let opts = ZenohOptions { connect: endpoint, serve_router: false };
    // Domain 117: no other test's keys.
    let a: Context = net::zenoh_context_on(&opts, 117).unwrap().into();
    let b: Context = net::zenoh_context_on(&opts, 117).unwrap().into();
    assert_ne!(zid(&a), zid(&b), "two Zenoh sessions");
    a_sample_and_a_request_go_from_a_to_b(a, b);
}

/// The participants of one process's graph share one Zenoh session, as
/// rmw_zenoh opens one per context: the second is the first's session, and
/// nodes on it discover each other, take each other's samples and answer
/// each other's requests inside it.
#[test]
fn the_participants_of_one_process_graph_share_one_zenoh_session() {
    let endpoint = free_endpoint();
    let _router = net::serve_zenoh_router(&ZenohOptions { connect: endpoint.clone(), serve_router: true }).unwrap();
    let graph = GraphOptions {
        external: vec![],
        reach: net::Reach::Localhost,
        security: Default::default(),
        lockstep: Default::default(),
        patience: Default::default(),
        simulators: None,
        quiet: true,
        min_workers: 1,
        rmw: Rmw::Zenoh,
        zenoh: ZenohOptions { connect: endpoint, serve_router: false },
        zenoh_session: Default::default(),
    };
    let a = graph.recorder_participant().unwrap();
    let b = graph.clone().recorder_participant().unwrap();
    assert_eq!(zid(&a), zid(&b), "one Zenoh session");
    a_sample_and_a_request_go_from_a_to_b(a, b);
}

/// The Zenoh session id of a Zenoh context.
fn zid(ctx: &Context) -> String {
    match ctx {
        Context::Zenoh(c) => c.session().zid().to_string(),
        Context::Dds(_) => panic!("not a Zenoh context"),
    }
}

/// A node on `a` publishes a light reading that wakes a waiter on a
/// subscription of a node on `b`, and its client's request to `b`'s server
/// is answered.
fn a_sample_and_a_request_go_from_a_to_b(a: Context, b: Context) {
    let lock = qos::of(Delivery::Lockstep);

    let mut sender = a.node("/kilobot_0", "controller", false).unwrap();
    let mut receiver = b.node("/", "kilobot_sim", false).unwrap();
    let publisher = sender.publisher::<wire::LightReading>("/kilobot_0/light", &lock).unwrap();
    let mut subscription = receiver.subscription::<wire::LightReading>("/kilobot_0/light", &lock).unwrap();
    let mut waiter = Waiter::new(4).unwrap();
    waiter.register(&mut subscription, Token(3)).unwrap();

    // The subscription is discovered before anything is sent (a sample
    // published before the peer's subscriber reached the router is lost).
    let start = Instant::now();
    while !a.readers().read("/kilobot_0/light") {
        assert!(start.elapsed() < Duration::from_secs(10), "the subscription was never discovered");
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = wire::LightReading { tick: 42, light: 0.625 };
    publisher.publish(sent.clone()).unwrap();
    let (got, _info) = wait_for(&mut waiter, Token(3), || subscription.take().unwrap());
    assert_eq!(got, sent);

    // A service: the request goes out at once, the answer is taken later.
    let mut server = receiver.server::<wire::SetLut>("/kilobot_0", "set_lut", &lock).unwrap();
    let mut client = sender.client::<wire::SetLut>("/kilobot_0", "set_lut", &lock).unwrap();
    let mut server_waiter = Waiter::new(2).unwrap();
    server_waiter.register(&mut server, Token(0)).unwrap();
    waiter.register(&mut client, Token(3)).unwrap();
    let genes = vec![0.25; 20];
    let start = Instant::now();
    let (id, request) = loop {
        // Sent again until the server's queryable is known (an unmatched query ends at once).
        let _ = client.send_request(wire::SetLutRequest { genes: genes.clone() }).unwrap();
        server_waiter.wait(Duration::from_millis(100)).unwrap();
        if let Some(r) = server.receive_request().unwrap() {
            break r;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "the request never reached the server");
    };
    assert_eq!(request.genes, genes);
    server.send_response(id, wire::SetLutResponse { success: true, message: "loaded".into() }).unwrap();
    let (answered, response) = wait_for(&mut waiter, Token(3), || client.receive_response().unwrap());
    assert_eq!(answered, id);
    assert!(response.success);
    assert_eq!(response.message, "loaded");
}
